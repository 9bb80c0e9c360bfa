"""Built-in plugin `stand_canopen`: the two-axis stand of two CiA 402 drives on CANopen (docs/protocols/stand-canopen.md)."""
