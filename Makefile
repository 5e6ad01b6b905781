# Developer shortcuts (not part of the extension zip). PY: the bpy venv of the README's Quick start.
PY ?= .venv/bin/python

.PHONY: zip demo test bench bench-full figure1 backends gpu-check

zip:
	$(PY) tools/build_extension.py

demo: zip
	$(PY) tools/vsgl_render.py --demo --output out/demo.exr --png out/demo.png

test:
	$(PY) -m pytest -q -p no:cacheprovider tests

# speed against error on the four bench scenes, Figure 1, the savings and a quick backend run
# (≈ 17 min on 2 cores); needs matplotlib and flip-evaluator in the venv:
# $(PY) -m pip install matplotlib flip-evaluator
bench:
	$(PY) bench/run.py
	$(PY) bench/figure1.py
	$(PY) bench/savings.py
	$(PY) bench/backends.py --quick
	$(PY) bench/node_materials.py

bench-full:
	$(PY) bench/run.py --full
	$(PY) bench/scene_scale.py
	$(PY) bench/figure1.py --full
	$(PY) bench/savings.py
	$(PY) bench/backends.py

figure1:
	$(PY) bench/figure1.py

backends:
	$(PY) bench/backends.py

gpu-check:
	bench/gpu_check.sh
