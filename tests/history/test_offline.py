"""The server stopped mid-session: saves go to the local queue, one line each, and arrive
exactly once when the server is back (on the next open, or by `triadcal history --sync`)."""
from triadcal.app.cli import main
from triadcal.app.history import HistoryStore, parse_target
from triadcal.app.history.offline import open_history, queue_path, save_calibration


def test_calibrations_saved_while_the_server_is_down_arrive_once(own_postgres_server, module, tmp_path, capsys):
    server, said = own_postgres_server, []
    url = server.url
    for k in range(3):
        assert save_calibration(module.calibration(k), url, station="stand-1", say=said.append).new
    server.stop()
    for k in range(3, 13):
        assert save_calibration(module.calibration(k), url, station="stand-1", say=said.append) is None
    queued = said[3:]
    assert len(queued) == 10 and all("the server is unreachable" in line and "offline queue" in line
                                     and "\n" not in line for line in queued)
    queue = queue_path(parse_target(url))
    with HistoryStore(str(queue)) as waiting:
        assert waiting.count() == 10

    server.start()
    assert main(["history", "--sync", "--db", url]) == 0
    assert f"sent 10 calibration(s) from the offline queue to {parse_target(url)}" in capsys.readouterr().out
    with open_history(url, say=said.append) as store:
        listed = store.calibrations("SN-1")
    assert len(said) == 13  # nothing left to send
    assert [c.date_utc[:4] for c in listed] == [str(2020 + k) for k in range(13)]  # each once, none lost
    assert {c.station for c in listed} == {"stand-1"}
    with HistoryStore(str(queue)) as waiting:
        assert waiting.count() == 0

    server.stop()
    late = module.calibration(13).save(tmp_path / "late.json")
    assert main(["history", "--add", str(late), "--db", url]) == 0
    assert "kept in the offline queue" in capsys.readouterr().out
    server.start()
    assert main(["history", "SN-1", "--db", url]) == 0  # the next successful open sends it
    out = capsys.readouterr().out
    assert "sent 1 calibration(s) from the offline queue" in out and "module SN-1: 14 calibration(s)" in out
