"""Built-in plugin `level_manual`: the extra step's level reading, entered by the operator."""
