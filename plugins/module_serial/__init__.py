"""Built-in plugin `module_serial`: the accelerometer module's binary frames on any pyserial URL
(docs/protocols/module-serial.md)."""
