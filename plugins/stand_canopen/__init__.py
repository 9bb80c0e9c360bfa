"""Built-in plugin `stand_canopen`: two CiA 402 drives on CANopen (docs/protocols/stand-canopen.md)."""
