# formcheck: every install goes into .venv, made here.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: install demo test lint fuzz bench validate clean system-deps station-bench station-shots

$(STAMP): pyproject.toml setup.py src/formcheck/detect/_kernels.pyx src/formcheck/imaging/_jpegrows.pyx
	@command -v cc >/dev/null || { echo "the install compiles formcheck's inner loops: it needs a C compiler (apt-get install gcc)"; exit 1; }
	@# the row-by-row JPEG decoder links the machine's libjpeg-turbo; without its header JPEGs decode whole first
	@test -f /usr/include/jpeglib.h || { if [ "$$(id -u)" = 0 ]; then echo "installing libjpeg62-turbo-dev"; \
	  apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends libjpeg62-turbo-dev; \
	  else echo "note: no jpeglib.h (apt-get install libjpeg62-turbo-dev): JPEG images will decode whole before they are measured"; fi; }
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install --quiet --upgrade pip
	$(BIN)/pip install --quiet -e ".[test]"
	touch $(STAMP)

install: $(STAMP)

demo: $(STAMP)
	$(BIN)/formcheck demo --out demo-output --force

# the station's tests start a PostgreSQL server and drive headless Chromium: Debian's packages
# (never a downloaded browser); installed here when missing (as root, as on CI)
system-deps:
	@missing=""; \
	ls /usr/lib/postgresql/*/bin/initdb >/dev/null 2>&1 || missing="$$missing postgresql"; \
	test -x /usr/bin/chromium || missing="$$missing chromium"; \
	if [ -n "$$missing" ]; then \
	  if [ "$$(id -u)" = 0 ]; then \
	    echo "installing$$missing"; \
	    apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends $$missing; \
	  else echo "the station tests need the Debian packages:$$missing (apt-get install$$missing)"; exit 1; fi; \
	fi

# lint and types: ruff (lint and format, pyproject.toml) and mypy (the package ships py.typed)
lint: $(STAMP)
	$(BIN)/ruff check src tests
	$(BIN)/ruff format --check src tests
	$(BIN)/mypy

test: $(STAMP) system-deps lint
	$(BIN)/python -m pytest -n 2 -q

# the fuzz suite's long run (about 10 000 cases; `make test` runs a few hundred per format):
# FORMCHECK_FUZZ selects the hypothesis profile of tests/fuzz/fuzzkit.py
fuzz: $(STAMP)
	FORMCHECK_FUZZ=long $(BIN)/python -m pytest -n 2 -q -p no:cacheprovider tests/fuzz tests/readers/test_reader_fuzz.py

# speed and accuracy figures into docs/benchmarks.md; includes the full validation runs when present
bench: $(STAMP)
	$(BIN)/python -m formcheck.devtools.bench --out docs/benchmarks.md \
	  $(if $(wildcard validate-output/ideal/results.json),--validation "ideal (2401)=validate-output/ideal/results.json") \
	  $(if $(wildcard validate-output/realistic/results.json),--validation "realistic=validate-output/realistic/results.json") \
	  $(if $(wildcard validate-output/ideal-3mm/results.json),--validation "ideal at 3 mm per pixel (1296x972 camera)=validate-output/ideal-3mm/results.json")

# the paper's protocol: all 2401 ideal scenes, 600 realistic ones, and 400 ideal ones seen by a
# camera of a quarter of the resolution (both detectors)
validate: $(STAMP)
	$(BIN)/formcheck validate --scene ideal --out validate-output/ideal --force
	$(BIN)/formcheck validate --scene realistic --subset 600 --out validate-output/realistic --force
	$(BIN)/formcheck validate --scene ideal --image-size 1296x972 --subset 400 --out validate-output/ideal-3mm --force

# the station's throughput (1000 uploads, 8 clients) into docs/benchmarks.md, and the README's screenshots
station-bench: $(STAMP) system-deps
	$(BIN)/python -m formcheck.station.benchmark --out docs/benchmarks.md

station-shots: $(STAMP) system-deps
	$(BIN)/python -m formcheck.station.screenshots --out docs/img

clean:
	rm -rf $(VENV) demo-output bench-output validate-output build
	rm -f src/formcheck/detect/_kernels.c src/formcheck/detect/_kernels.*.so src/formcheck/imaging/_jpegrows.c src/formcheck/imaging/_jpegrows.*.so
