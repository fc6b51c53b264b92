# Repository root on sys.path: the tests import this checkout's exuhoist (and its exuhoist.validation).


def pytest_sessionfinish(session, exitstatus):
    """A skipped test fails the run: every dependency of the tests is installed by the test
    extra, so a skip means a broken install (set EXUHOIST_ALLOW_SKIPS=1 to allow them)."""
    import os
    reporter = session.config.pluginmanager.get_plugin("terminalreporter")
    if reporter is None or os.environ.get("EXUHOIST_ALLOW_SKIPS"):
        return
    skipped = reporter.stats.get("skipped", [])
    if skipped and session.exitstatus == 0:
        reporter.write_line(f"{len(skipped)} test(s) skipped: a skip means a dependency is "
                            f"missing (EXUHOIST_ALLOW_SKIPS=1 allows it)", red=True)
        session.exitstatus = 1
