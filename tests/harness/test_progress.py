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
