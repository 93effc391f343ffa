# The AWD ECU's CAN bus (thesis 3.1: MPC555, CAN 2.0A at 500 kbit/s; frames: vehicles/can/dil_awd.dbc).
# Loaded by dil_app.config.can_file.load_can_config(); every field can be overridden from code.
interface: virtual   # [-] python-can interface: virtual (in process), socketcan, pcan, vector, kvaser, ...
channel: null        # [-] interface channel (vcan0, can0, PCAN_USBBUS1, 0); null: a private virtual channel
bitrate: 500000      # [bit/s] thesis 3.1 (ignored by the virtual interface)
log_file: null       # [-] null, or a .blf / .asc file receiving every frame (uses the python-can bus)
fast: true           # [-] true: in-process mailboxes and compiled codecs when the interface is virtual
                     #     and nothing is logged (the headless speed goal); false: always the python-can bus
