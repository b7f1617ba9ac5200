"""One naming convention for the modules behind the console scripts (docs/design.md, "Module
names"): a ROS node executable lives in `<what>_node.py`, every other command in
`cli_<tool>.py`, `<tool>` being the command without its `aba-` / `crossing-` prefix."""
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
ENTRY = re.compile(r"'(?P<command>[\w-]+) = (?P<module>[\w.]+):main'")


def console_scripts() -> list[tuple[str, str]]:
    out = []
    for setup in sorted(ROOT.glob('src/*/setup.py')):
        out += [(m['command'], m['module']) for m in ENTRY.finditer(setup.read_text())]
    return out


def test_every_console_script_module_follows_the_convention():
    scripts = console_scripts()
    assert len(scripts) >= 20
    for command, module in scripts:
        name = module.rsplit('.', 1)[-1]
        tool = re.sub(r'^(aba|crossing)-', '', command).replace('-', '_')
        assert name.endswith('_node') or name == f'cli_{tool}', (command, module)
        source = ROOT / 'src' / module.split('.')[0] / (module.replace('.', '/') + '.py')
        assert source.is_file(), source
        if name.endswith('_node'):   # a node: its module holds a Node class, main runs it
            assert re.search(r'^class \w+\((rclpy\.node\.)?Node\)', source.read_text(), re.M), module
