"""Built-in plugin `stand_serial`: the two-axis stand over an ASCII line protocol on any pyserial URL
(docs/protocols/stand-serial.md)."""
