"""Rewrite the wheel builder's paths left in a venv's ROS 2 CMake exports and ament index.

The ros-jazzy PyPI wheels ship files under ``<venv>/share`` naming
``/opt/python/cp3XY-cp3XY/...`` (the builder's interpreter); CMake then stops with
"Imported target ... includes non-existent path" (docs/ros2-from-pypi.md).
Idempotent: a second run finds nothing to rewrite.
"""
import pathlib
import sys
import sysconfig


def main(venv: str) -> int:
    prefix = pathlib.Path(venv).resolve()
    tag = f'cp{sys.version_info.major}{sys.version_info.minor}'
    pyver = f'python{sys.version_info.major}.{sys.version_info.minor}'
    bogus = f'/opt/python/{tag}-{tag}'
    site = pathlib.Path(sysconfig.get_paths()['purelib'])
    # longest first: include dir, site-packages, then the bare prefix
    rewrites = [
        (f'{bogus}/include/{pyver}', sysconfig.get_paths()['include']),
        (f'{bogus}/lib/{pyver}/site-packages', str(site)),
        (bogus, str(prefix)),
    ]
    changed = 0
    for path in (prefix / 'share').rglob('*'):
        if not path.is_file() or path.is_symlink():
            continue
        try:
            text = path.read_text()
        except (UnicodeDecodeError, OSError):
            continue
        if bogus not in text:
            continue
        for old, new in rewrites:
            text = text.replace(old, new)
        path.write_text(text)
        changed += 1
    print(f'[setup] fixed builder paths in {changed} files under {prefix / "share"}')
    return 0


if __name__ == '__main__':
    sys.exit(main(sys.argv[1]))
