"""Built-in plugin `level_serial`: a digital inclinometer on a serial link reads the extra step."""
