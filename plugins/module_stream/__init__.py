"""The configurable stream module: a board that prints lines or sends fixed binary frames."""
