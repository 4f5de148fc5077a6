"""The form every message for bad input has (used by messages_test and adversarial_test):
exit status 1 or 2; one line on stderr that starts with "error: ", names the file, holds only
printable ASCII, is at most 300 characters beyond the file's path, and carries no library text.
"""
import os
import re

LIBRARY_TEXT = re.compile(r"json\.exception|what\(\)|std::|basic_string|terminate called")


def problem_with(returncode, stderr, path):
    """What is wrong with the way a run failed on `path` (stderr as bytes), or None."""
    if returncode not in (1, 2):
        return "exit %d: %r" % (returncode, stderr[-300:])
    if not stderr.endswith(b"\n") or stderr.count(b"\n") != 1:
        return "not one line: %r" % stderr[:400]
    line = stderr[:-1]
    if any(c < 0x20 or c > 0x7E for c in line):
        return "unprintable bytes: %r" % line[:400]
    text = line.decode()
    if not text.startswith("error: ") or os.path.basename(path) not in text:
        return "does not name the file: %r" % text[:400]
    if len(text) > 300 + len(path):
        return "%d characters: %r" % (len(text), text[:400])
    if LIBRARY_TEXT.search(text):
        return "library text: %r" % text[:400]
    return None
