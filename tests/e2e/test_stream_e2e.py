"""`triadcal record --module stream` against a plain socket server that prints `t,wx,wy,wz` lines,
as any board's program would: the recording holds exactly the lines printed, one period apart."""
import socket
import threading
import time

import numpy as np

from triadcal.app.cli import main
from triadcal.app.recording.reader import read_recording

RATE_HZ = 200.0


def printed(k: np.ndarray) -> np.ndarray:
    """What the server prints for sample k: outputs a test can recognise, in counts."""
    return np.stack([k % 1000, -(k % 500), 1000 + k % 7], axis=-1).astype(float)


class CsvServer:
    """A TCP server on 127.0.0.1 that, once a client connects, prints one csv line per sample
    at RATE_HZ (its clock starting at the connection) until stopped."""

    def __init__(self):
        self._server = socket.create_server(("127.0.0.1", 0))
        self.port = self._server.getsockname()[1]
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._serve, name="csv server", daemon=True)
        self._thread.start()

    def _serve(self) -> None:
        self._server.settimeout(0.2)  # to look at the stop flag while nobody connects
        while not self._stop.is_set():
            try:
                client, _ = self._server.accept()
                break
            except TimeoutError:
                continue
        else:
            return
        start, k = time.monotonic(), 0
        with client:
            while not self._stop.wait(0.005):  # pacing the stream, not a test waiting
                due = int((time.monotonic() - start) * RATE_HZ)
                lines = [f"{i / RATE_HZ:.3f},{w[0]:.0f},{w[1]:.0f},{w[2]:.0f}\n"
                         for i, w in zip(range(k, due), printed(np.arange(k, due)))]
                k = due
                try:
                    client.sendall("".join(lines).encode())
                except OSError:  # the recorder closed the link
                    return

    def close(self) -> None:
        self._stop.set()
        self._thread.join(timeout=10.0)
        self._server.close()


def test_record_a_board_printing_csv_over_a_socket(tmp_path, capsys):
    server = CsvServer()
    try:
        code = main(["record", "--stand", "sim", "--stand-set", "peak_rate_deg_s=3600",
                     "--stand-set", "peak_acc_deg_s2=36000", "--trajectory", "static-6",
                     "--dwell-s", "0.3", "--move-s", "0.2",
                     "--module", "stream", "--module-set", f"url=socket://127.0.0.1:{server.port}",
                     "--module-set", "format=csv", "--module-set", f"sample_rate_hz={RATE_HZ}",
                     "--module-set", "timeout_s=5",
                     "--out", str(tmp_path / "rec")])
    finally:
        server.close()
    out = capsys.readouterr().out
    assert code == 0 and out.startswith("complete: "), out
    recording = read_recording(tmp_path / "rec")
    t, outputs = recording.outputs[:, -2], recording.outputs[:, 1:4]  # the board's own stamps
    assert recording.complete and len(t) > 6 * 0.3 * RATE_HZ
    k = np.round((t - t[0]) * RATE_HZ).astype(int)
    assert np.all(np.diff(k) == 1)  # every line, one period apart
    first = int(np.flatnonzero((printed(np.arange(2000)) == outputs[0]).all(axis=1))[0])
    np.testing.assert_array_equal(outputs, printed(first + k))  # exactly what the server printed
