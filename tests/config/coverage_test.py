"""Every static_assert in config/ (and config/tools/) has a compile-fail mutation: each message
must contain the expected text of at least one ConfigHeader.Rejects* test (mutations.cmake, which
writes the expected texts one a line), and each expected text must name exactly one message, so
that a check added without its mutation, or a message reworded away from its test, fails here.
Usage: coverage_test.py SOURCE_DIR EXPECTS_FILE
"""
import glob
import os
import re
import sys


def messages(source_dir):
    """(header, message) of every static_assert, its string literals joined."""
    found = []
    headers = sorted(glob.glob(os.path.join(source_dir, "config", "*.hpp")) +
                     glob.glob(os.path.join(source_dir, "config", "tools", "*.hpp")))
    literal = r'"(?:[^"\\]|\\.)*"'
    statement = re.compile(r"static_assert\(((?:" + literal + r"|[^\";])*)\);")
    for header in headers:
        with open(header, encoding="utf-8") as f:
            text = re.sub(r"//[^\n]*", "", f.read())
        for match in statement.finditer(text):
            parts = re.findall(literal, match.group(1))
            if not parts:
                sys.exit(f"a static_assert without a message in {header}: {match.group(0)}")
            found.append((os.path.relpath(header, source_dir), "".join(p[1:-1] for p in parts)))
    return found


def names(message, expect):
    """expect is in message at its start or after a character that does not continue a word
    (so "link: ports" does not name "sim_link: ports")."""
    at = message.find(expect)
    return at == 0 or (at > 0 and not (message[at - 1].isalnum() or message[at - 1] == "_"))


def main():
    source_dir, expects_file = sys.argv[1], sys.argv[2]
    with open(expects_file, encoding="utf-8") as f:
        expects = [line.rstrip("\n") for line in f if line.strip()]
    checks = messages(source_dir)
    uncovered = [f"{h}: '{m}'" for h, m in checks if not any(names(m, e) for e in expects)]
    ambiguous = [f"'{e}' names {n} checks" for e in expects
                 if (n := sum(names(m, e) for _, m in checks)) != 1]
    if uncovered or ambiguous:
        print("config checks without a mutation:\n  " + "\n  ".join(uncovered))
        print("expected texts that do not name exactly one check:\n  " + "\n  ".join(ambiguous))
        return 1
    print(f"{len(checks)} static_asserts in config/, each with a mutation ({len(expects)} mutations)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
