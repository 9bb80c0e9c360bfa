"""An example triadcal plugin: the `example-lines` accelerometer module. Imports nothing, so
that loading the entry point (triadcal_example.plugin) stays cheap."""
