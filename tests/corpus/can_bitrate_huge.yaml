interface: virtual
bitrate: 1000000000000
