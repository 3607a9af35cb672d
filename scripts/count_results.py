#!/usr/bin/python3
"""Counts test cases in catkin's JUnit XML results: prints 'N passed, N failed, N skipped'.

catkin_test_results adds up the 'tests' attribute of both <testsuites> and <testsuite>, which
counts every gtest case twice; counting <testcase> elements does not.
"""
import pathlib
import sys
import xml.etree.ElementTree as ET


def _excerpt(problem, lines=12):
    """The failure's message and the last lines of its text: what a CI log shows of it."""
    text = "\n".join(t for t in (problem.get("message", ""), problem.text or "") if t).strip()
    return "\n".join("    " + line for line in text.splitlines()[-lines:])


def main(results_dir):
    passed = failed = skipped = 0
    for path in sorted(pathlib.Path(results_dir).rglob("*.xml")):
        try:
            root = ET.parse(path).getroot()
        except ET.ParseError:
            print(f"unreadable result file: {path}", file=sys.stderr)
            failed += 1
            continue
        cases = list(root.iter("testcase"))
        if not cases and (root.get("errors", "0") != "0" or root.get("failures", "0") != "0"):
            failed += 1  # a rostest whose nodes died before any case ran
        for case in cases:
            problem = case.find("failure")
            if problem is None:
                problem = case.find("error")
            if problem is not None:
                failed += 1
                print(f"FAILED: {path.name}: {case.get('classname')}.{case.get('name')}",
                      file=sys.stderr)
                print(_excerpt(problem), file=sys.stderr)
            elif case.find("skipped") is not None or case.get("status") == "notrun":
                skipped += 1
            else:
                passed += 1
    print(f"{passed} passed, {failed} failed, {skipped} skipped")
    return 0 if failed == 0 and passed > 0 else 1


if __name__ == "__main__":
    sys.exit(main(sys.argv[1]))
