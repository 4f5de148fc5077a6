"""The tally shared by the real-client check scripts: every check counts, failures are printed
as they happen, and summary() prints the 'N passed, N failed' line ctest logs show."""

_failures = []
_passes = 0


def check(condition, message):
    global _passes
    if condition:
        _passes += 1
    else:
        _failures.append(message)
        print("FAIL:", message)


def summary():
    """Prints the closing line and returns the exit status."""
    print(f"{_passes} passed, {len(_failures)} failed")
    return 1 if _failures else 0
