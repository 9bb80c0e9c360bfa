"""Built-in plugin `module_mavlink`: a flight controller's IMU over MAVLink (docs/protocols/module-mavlink.md)."""
