# The README's two commands: `make demo` (main job) and `make test`.
.PHONY: setup demo test clean

setup:
	@bash tools/setup.sh

demo: setup
	@bash tools/demo.sh

test: setup
	@bash tools/test.sh

clean:
	rm -rf build install log
