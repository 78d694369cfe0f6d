#!/usr/bin/python3
"""scikit-image's marching_cubes on a raw NRRD volume, for the isosurface step of the benchmark.

usage: skimage_marching_cubes.py CT.nrrd ISOVALUE_HU [ISOVALUE_HU ...]
Prints one JSON object: seconds and triangles per isovalue (reading the file is not timed).
"""
import json
import sys
import time

import numpy as np
from skimage.measure import marching_cubes


def read_raw_nrrd(path):
    with open(path, "rb") as f:
        data = f.read()
    end = data.index(b"\n\n") + 2
    fields = dict(line.split(": ", 1) for line in data[:end].decode().splitlines()[1:] if ": " in line)
    assert fields["encoding"] == "raw" and fields["type"] == "short", "needs a raw int16 NRRD (ivorybill phantom --raw)"
    i, j, k = (int(v) for v in fields["sizes"].split())
    return np.frombuffer(data, dtype="<i2", offset=end).reshape(k, j, i)


volume = read_raw_nrrd(sys.argv[1])
result = {"voxels": int(volume.size)}
for iso in sys.argv[2:]:
    t = time.perf_counter()
    verts, faces, _, _ = marching_cubes(volume, level=float(iso))
    result[iso] = {"seconds": round(time.perf_counter() - t, 3), "triangles": int(len(faces))}
print(json.dumps(result))
