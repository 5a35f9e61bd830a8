#!/usr/bin/env python3
"""Prints each command's median from a hyperfine --export-json file and the
ratio of the first command's median (the baseline) to it.

Usage: python3 bench/ratios.py RESULTS.json
"""
import json
import sys

results = json.load(open(sys.argv[1]))["results"]
base = results[0]["median"]
for r in results:
    print(f'{r["command"]:28s} median {r["median"]:8.3f} s   baseline/this = {base / r["median"]:7.2f}x')
