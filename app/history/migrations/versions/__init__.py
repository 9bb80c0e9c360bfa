"""One file per schema revision, in order; a released revision is never edited."""
