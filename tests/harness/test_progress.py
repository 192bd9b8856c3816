"""harness.progress: the one progress protocol, progress(done, total, failed)."""
import io

from harness.progress import Progress


def test_progress_line_counts_done_and_failed():
    buf = io.StringIO()
    p = Progress("sweep", stream=buf, tty=True)
    for done, failed in ((1, 0), (2, 1), (3, 1)):
        p(done, 3, failed)
    text = buf.getvalue()
    assert "3/3, 1 failed" in text and "s left" in text and "[" in text
    log = io.StringIO()
    q = Progress("sweep", stream=log, tty=False)
    for k in range(1, 21):
        q(k, 20)
    lines = log.getvalue().splitlines()
    assert len(lines) == 10 and lines[-1].startswith("sweep: 20/20,")


def test_a_gain_design_that_is_not_cached_announces_itself_once(monkeypatch, capsys):
    from harness.progress import design_notice
    from harness.servo import drives
    from harness.servo.controllers import PIDGains

    designed = []
    monkeypatch.setattr(drives, "_designed", lambda *key: designed.append(key) or PIDGains(kp=1.0))
    monkeypatch.setattr(drives, "_SEEDED", {})
    monkeypatch.setattr(drives, "_BY_MODEL", {})
    monkeypatch.setattr(drives, "design_hook", design_notice)
    drives.make_config("single-b0", "semi", controller="pid")
    drives.make_config("single-b0", "semi", controller="pid")  # cached: no second design, no second line
    err = capsys.readouterr().err.splitlines()
    assert len(designed) == 1
    assert err == ["designing gains for single-b0/semi (pid, python-control: a few seconds) ..."]


def test_an_interrupted_bar_line_is_ended_before_the_next_message():
    from harness.progress import end_line

    buf = io.StringIO()
    Progress("sweep", stream=buf, tty=True)(1, 4)
    end_line(buf)
    end_line(buf)  # only once
    assert buf.getvalue().endswith("s left\n") and buf.getvalue().count("\n") == 1
