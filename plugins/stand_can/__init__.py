"""Built-in plugin `stand_can`: the two-axis stand on a CAN bus through python-can (docs/protocols/stand-can.md)."""
