# The AWD ECU's CAN bus (thesis 3.1: MPC555, CAN 2.0A at 500 kbit/s; frames: vehicles/can/dil_awd.dbc).
# Loaded by dil_app.config.can_file.load_can_config(); every field can be overridden from code.
interface: virtual   # [-] python-can interface: virtual (in process), socketcan, pcan, vector, kvaser, ...
channel: null        # [-] interface channel (vcan0, can0, PCAN_USBBUS1, 0); null: a private virtual channel
bitrate: 500000      # [bit/s] thesis 3.1 (ignored by the virtual interface)
log_file: null       # [-] null, or a .blf / .asc file receiving every frame (uses the python-can bus)
fast: true           # [-] true: in-process mailboxes and compiled codecs when the interface is virtual
                     #     and nothing is logged (the headless speed goal); false: always the python-can bus
# Hardware in the loop (dil ecu, --ecu external: dil_app/ecu/hil.py). interface serial with a
# pseudo-terminal channel joins two processes of one machine (python -m dil_app.adapters.pty_bridge).
watchdog_timeout: 0.050  # [s] a command frame later than this (wall time) or missing: the coupling's safe state;
                         #     5 ECU periods, as coupling_timeout in faults.yaml (plausible 0.02-0.2)
connect_timeout: 30.0    # [s] how long the first sensor set waits for the external ECU to answer
dbc: null               # [-] the DBC of the frames (relative to this file); null: vehicles/can/dil_awd.dbc
