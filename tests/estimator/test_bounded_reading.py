"""A run is read in bounded pieces whatever the file holds (issue 25): a sparse file's NUL bytes, a
line without end and a BOM are each one line naming the file, never a file read whole into memory."""
import os
import subprocess
import sys
import textwrap

import numpy as np
import pytest

from triadcal.app.cli import main
from triadcal.app.session.formats import RUN, get_reader
from triadcal.estimator.runfile import RunData, RunFileError, RunMeta, read_run, read_run_blocks, write_run


def _run(n=200):
    rng = np.random.default_rng(1)
    return RunData(np.arange(n) / 100.0, rng.normal(0, 1, (n, 2)), 1500 + rng.normal(0, 100, (n, 3)), RunMeta())


@pytest.fixture
def good(tmp_path):
    path = tmp_path / "run.csv"
    write_run(path, _run())
    return path


def _sparse(path, size):
    """The file grown to `size` bytes with a hole: NUL bytes that take no disk."""
    with open(path, "r+b") as out:
        out.truncate(size)


def test_a_sparse_file_is_refused_at_its_first_nul_byte(good):
    good.write_bytes(b"")
    _sparse(good, 1 << 30)
    with pytest.raises(RunFileError, match=r"^run\.csv: the file holds NUL bytes from byte 0: truncated or sparse\?$"):
        read_run(good)


def test_nul_bytes_after_real_rows_are_refused_with_their_offset(good):
    size = good.stat().st_size
    _sparse(good, size + (1 << 30))
    with pytest.raises(RunFileError, match=rf"^run\.csv: the file holds NUL bytes from byte {size}: truncated or "
                                           r"sparse\?$"):
        read_run(good)


def test_a_nul_byte_within_a_row_is_refused_too(good):
    raw = bytearray(good.read_bytes())
    at = raw.index(b"\n", 500) + 3
    raw[at] = 0
    good.write_bytes(bytes(raw))
    with pytest.raises(RunFileError, match=rf"NUL bytes from byte {at}:"):
        read_run(good)


def test_a_line_longer_than_the_bound_is_refused_with_its_row(good):
    lines = good.read_bytes().split(b"\n")
    lines[4] = b"1" * (5 << 20)  # 5 MB: far beyond any row
    good.write_bytes(b"\n".join(lines))
    with pytest.raises(RunFileError, match=r"^run\.csv: row 5 is longer than \d+ bytes"):
        read_run(good)


def test_a_header_longer_than_the_bound_is_refused_as_row_1(good):
    good.write_bytes(b"t_s," * (1 << 20))
    with pytest.raises(RunFileError, match=r"^run\.csv: row 1 is longer than"):
        read_run(good)


def test_a_carriage_return_inside_a_row_is_one_line_naming_the_row(good):
    lines = good.read_bytes().split(b"\n")
    lines[6] = lines[6].replace(b",", b",\"\r", 1)
    good.write_bytes(b"\n".join(lines))
    with pytest.raises(RunFileError, match=r"^run\.csv: row 7"):
        read_run(good)


def test_a_utf8_bom_is_read_as_the_same_run(good):
    plain = read_run(good)
    good.write_bytes(b"\xef\xbb\xbf" + good.read_bytes())
    with_bom = read_run(good)
    assert np.array_equal(with_bom.t, plain.t) and np.array_equal(with_bom.outputs, plain.outputs)
    assert np.array_equal(with_bom.angles_rad, plain.angles_rad)
    assert get_reader(good) is RUN


@pytest.mark.parametrize("method", ["static", "scalar", "dynamic"])
def test_calibrate_refuses_a_sparse_run_in_one_line(good, method, capsys):
    good.write_bytes(b"")
    _sparse(good, 2 << 30)
    assert main(["calibrate", str(good), "--method", method]) == 2
    err = capsys.readouterr().err.strip()
    assert err.endswith("run.csv: the file holds NUL bytes from byte 0: truncated or sparse?") and "\n" not in err


READ_IN_A_CHILD = textwrap.dedent("""
    import resource, sys
    from triadcal.estimator.runfile import RunFileError, read_run
    resource.setrlimit(resource.RLIMIT_AS, (3 << 30, 3 << 30))  # the old reader must not take the machine
    try:
        read_run(sys.argv[1])
    except RunFileError as exc:
        print(exc)
    # VmHWM: this process image's own peak (ru_maxrss would also hold the forking test worker's size).
    status = dict(line.split(":", 1) for line in open("/proc/self/status"))
    print(int(status["VmHWM"].split()[0]) // 1024)
""")


def test_reading_two_gigabytes_of_nul_after_real_rows_stays_small(good):
    """Peak memory of a child that reads the file (its own process image's high-water mark)."""
    _sparse(good, good.stat().st_size + (2 << 30))
    child = subprocess.run([sys.executable, "-c", READ_IN_A_CHILD, str(good)], capture_output=True, text=True,
                           env={**os.environ, "OPENBLAS_NUM_THREADS": "1"}, timeout=120)
    *message, peak_mb = child.stdout.split("\n")[:-1] or ["", "0"]
    assert child.returncode == 0 and "NUL bytes" in message[0], child.stderr[-500:]
    assert int(peak_mb) < 300


def test_blocks_of_a_long_run_are_read_lazily_and_checked_as_a_whole(good):
    meta, blocks = read_run_blocks(good, block_rows=64)
    parts = list(blocks)
    assert [b.samples for b in parts] == [64, 64, 64, 8]
    assert np.array_equal(np.concatenate([b.t for b in parts]), read_run(good).t)
