"""The emulated rig and the byte links the wire-protocol emulators share."""
