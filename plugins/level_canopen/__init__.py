"""Built-in plugin `level_canopen`: a CiA 410 inclinometer on CANopen (docs/protocols/level-canopen.md)."""
