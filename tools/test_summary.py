"""Print one closing line over every JUnit file the test run wrote: "N passed, N failed, N skipped".

Exit 1 when any test failed or errored, or when no test ran at all.
"""
import pathlib
import sys
import xml.etree.ElementTree as ET


def main(build_dir: str) -> int:
    passed = failed = skipped = 0
    for xml in sorted(pathlib.Path(build_dir).glob('*/pytest.xml')):
        for case in ET.parse(xml).getroot().iter('testcase'):
            if case.find('failure') is not None or case.find('error') is not None:
                failed += 1
                print(f'FAILED {xml.parent.name}: {case.get("classname")}.{case.get("name")}')
            elif case.find('skipped') is not None:
                skipped += 1
            else:
                passed += 1
    print(f'{passed} passed, {failed} failed, {skipped} skipped')
    return 1 if failed or passed == 0 else 0


if __name__ == '__main__':
    sys.exit(main(sys.argv[1]))
