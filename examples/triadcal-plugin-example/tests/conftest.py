"""The conformance kit's link fixtures (pty_link, tcp_link, can_channel) for these tests."""
pytest_plugins = ["triadcal.plugins.testing.links"]
