"""The conformance suite of an AccelerometerModule: rate and unit, samples 1 / rate apart on
the context's clock, a stream that stops and starts again, and the error a dropped link
ends the stream with."""
from __future__ import annotations

import numpy as np
import pytest

from triadcal.plugins.api import AccelerometerModule, OutputBlock

from .conformance import StreamConformance
from .harness import Connection, collect, read_apart


class ModuleConformance(StreamConformance):
    """Subclass it with plugin_name, plugin, device_name and the fixture `connection`; override
    what your module states:

    quiet_reads: reads after stop() (poll_s apart) that must bring nothing new;
    and what StreamConformance lists.
    """

    kind = "module"
    samples = 20
    quiet_reads = 10

    def stream(self, connection: Connection, module: AccelerometerModule, samples: int):
        """(t, outputs, lost) of at least `samples` samples, each block checked against the API."""
        def read() -> OutputBlock:
            block = module.read_outputs()
            assert isinstance(block, OutputBlock) and block.unit == module.unit
            assert block.outputs.shape == (len(block.t_s), 3) and block.lost >= 0
            return block

        return collect(read, lambda t, w: len(t) >= samples, connection.timeout_s, connection.poll_s)

    def test_it_states_a_sample_rate_and_a_unit(self, device):
        assert device.sample_rate_hz > 0 and device.unit in ("mV", "counts")

    def test_samples_come_one_period_apart_on_the_context_clock(self, device, connection):
        device.start()
        connection.after_start()
        t, outputs, _ = self.stream(connection, device, self.samples)
        assert np.all(np.isfinite(outputs))
        self.check_stamps(connection, t)
        assert np.median(np.diff(t)) == pytest.approx(1.0 / device.sample_rate_hz, rel=1e-3)

    def test_stop_ends_the_stream_and_start_resumes_it(self, device, connection):
        device.start()
        connection.after_start()
        before, _, _ = self.stream(connection, device, 1)
        device.stop()
        device.read_outputs()  # what arrived before the stop took effect
        quiet = read_apart(device.read_outputs, self.quiet_reads, connection.poll_s)
        assert sum(len(block.t_s) for block in quiet) == 0, "samples after stop()"
        device.start()
        after, _, _ = self.stream(connection, device, 1)
        assert after[0] > before[-1]

    def test_a_dropped_link_ends_the_stream_with_link_lost(self, device, connection):
        if connection.drop_link is None:
            pytest.skip("this connection cannot drop its link")
        device.start()
        connection.after_start()
        self.stream(connection, device, 1)
        self.check_link_lost(connection, device, device.read_outputs)
