interface: virtual
channel: "vé"
