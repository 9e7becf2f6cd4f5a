"""Running ``synchrosim.cli.main.main(argv)`` in-process, and what a user error must look like."""

from synchrosim.cli.main import main


def call(capsys, *args):
    """Run main() in-process; return (exit code, stdout, stderr)."""
    try:
        rc = main([str(a) for a in args])
    except SystemExit as e:  # argparse (--help, usage errors)
        rc = e.code
    out, err = capsys.readouterr()
    return rc, out, err


def assert_user_error(rc, err, *parts):
    """Exit code 2, one line on stderr naming what was wrong (each part, or any spelling of a tuple of
    parts), no traceback."""
    assert rc == 2, (rc, err)
    assert "Traceback" not in err
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    for part in parts:
        if isinstance(part, tuple):  # any of these spellings
            assert any(p in lines[0] for p in part), (part, lines[0])
        else:
            assert part in lines[0], (part, lines[0])
