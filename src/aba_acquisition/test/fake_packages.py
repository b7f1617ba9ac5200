"""Fake driver packages (nidaqmx, gpiod) written into a folder and imported from there: the
hardware sources run against the small part of the real driver API they use, with no card here."""
import sys
import textwrap


def install_fake_package(directory, files: dict):
    """Write `files` (relative path -> source) into `directory`; returns it (for PYTHONPATH)."""
    for rel, text in files.items():
        path = directory / rel
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(textwrap.dedent(text))
    return directory


def _loaded(name: str) -> list:
    return [m for m in sys.modules if m == name or m.startswith(name + '.')]


def import_fake_package(name: str, files: dict, directory, monkeypatch):
    """Fixture body: package `name` imported from `files` installed in `directory`, yielded; the
    real package (if any) is hidden meanwhile and the fake one forgotten afterwards."""
    install_fake_package(directory, files)
    monkeypatch.syspath_prepend(str(directory))
    for mod in _loaded(name):
        monkeypatch.delitem(sys.modules, mod)
    yield __import__(name)
    for mod in _loaded(name):
        del sys.modules[mod]
