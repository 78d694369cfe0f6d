#!/usr/bin/env python3
"""Writes small, valid inputs for the fuzz targets of tests/fuzz: one folder per target under the folder given.

Each seed is a few hundred bytes: a 4 x 4 x 4 volume in each of its formats' main variants (raw and compressed,
both byte orders, attached and detached data), short text files for the markup, marker, mesh and results
readers, and variants of the patagium's materials file. They are made here rather than committed so that the
repository holds no binary test data; the detached seeds name the fixed data files the targets write beside
their input (fuzz_support.h: "data.raw", 4 x 4 x 4 little-endian int16, and "data.raw.gz").
  tests/fuzz/make_seeds.py OUT_DIR
"""

import gzip
import json
import os
import struct
import sys
import zlib

N = 4
VOXELS = [v * 37 - 1000 for v in range(N * N * N)]  # the values of the targets' data.raw


def int16_bytes(big_endian=False):
    return struct.pack((">" if big_endian else "<") + "%dh" % len(VOXELS), *VOXELS)


def write(out, target, name, data):
    folder = os.path.join(out, target)
    os.makedirs(folder, exist_ok=True)
    if isinstance(data, str):
        data = data.encode()
    with open(os.path.join(folder, name), "wb") as f:
        f.write(data)


def nrrd_header(type_name="short", encoding="raw", endian="little", extra=""):
    return (
        "NRRD0004\n# a comment\ntype: %s\ndimension: 3\nspace: left-posterior-superior\nsizes: 4 4 4\n"
        "space directions: (0.5,0,0) (0,0.5,0) (0,0,1.25)\nkinds: domain domain domain\nendian: %s\n"
        "encoding: %s\nspace origin: (-1,-2,-3)\n%s" % (type_name, endian, encoding, extra)
    )


def nrrd_seeds(out):
    write(out, "nrrd", "raw_le.nrrd", (nrrd_header() + "\n").encode() + int16_bytes())
    write(out, "nrrd", "raw_be.nrrd", (nrrd_header(endian="big") + "\n").encode() + int16_bytes(True))
    write(out, "nrrd", "gzip.nrrd", (nrrd_header(encoding="gzip") + "\n").encode() + gzip.compress(int16_bytes()))
    labels = bytes(v % 7 for v in range(N * N * N))
    write(out, "nrrd", "labels.nrrd", (nrrd_header("uchar", extra="content: labels\nid:=a\\nb\n") + "\n").encode() + labels)
    floats = struct.pack("<%df" % len(VOXELS), *[float(v) for v in VOXELS])
    ras = nrrd_header("float").replace("left-posterior-superior", "right-anterior-superior")
    write(out, "nrrd", "float_ras.nrrd", (ras + "byte skip: 0\n\n").encode() + floats)
    ushort = struct.pack("<%dH" % len(VOXELS), *[v + 1000 for v in VOXELS])
    write(out, "nrrd", "ushort_nospace.nrrd",
          ("NRRD0001\ntype: unsigned short\ndimension: 3\nsizes: 4 4 4\nspacings: 1 1 2\nencoding: raw\n"
           "endian: little\n\n").encode() + ushort)
    # Detached headers naming the targets' fixed data files.
    write(out, "nhdr", "raw.nhdr", nrrd_header(extra="data file: data.raw\n"))
    write(out, "nhdr", "gzip.nhdr", nrrd_header(encoding="gzip", extra="data file: data.raw.gz\n"))
    write(out, "nhdr", "skip.nhdr", nrrd_header(type_name="uchar", extra="byte skip: -1\ndata file: data.raw\n"))
    write(out, "nhdr", "list.nhdr", nrrd_header(extra="line skip: 0\ndata file: LIST\ndata.raw\n"))


def metaimage_header(element_type="MET_SHORT", msb=False, compressed=False, data_file="LOCAL", extra=""):
    return (
        "ObjectType = Image\nNDims = 3\nBinaryData = True\nBinaryDataByteOrderMSB = %s\nCompressedData = %s\n"
        "TransformMatrix = 1 0 0 0 1 0 0 0 1\nOffset = -1 -2 -3\nCenterOfRotation = 0 0 0\n"
        "AnatomicalOrientation = RAI\nElementSpacing = 0.5 0.5 1.25\nDimSize = 4 4 4\n%sElementType = %s\n"
        "ElementDataFile = %s\n" % ("True" if msb else "False", "True" if compressed else "False", extra, element_type,
                                    data_file)
    )


def metaimage_seeds(out):
    write(out, "metaimage", "local.mha", metaimage_header().encode() + int16_bytes())
    write(out, "metaimage", "local_msb.mha", metaimage_header(msb=True).encode() + int16_bytes(True))
    packed = zlib.compress(int16_bytes())
    write(out, "metaimage", "local_zlib.mha",
          metaimage_header(compressed=True, extra="CompressedDataSize = %d\n" % len(packed)).encode() + packed)
    write(out, "metaimage", "detached.mhd", metaimage_header(data_file="data.raw"))
    write(out, "metaimage", "detached_headersize.mhd", metaimage_header("MET_UCHAR", data_file="data.raw",
                                                                        extra="HeaderSize = -1\n"))


def nifti(datatype=4, bitpix=16, data=None, slope=1.0, inter=0.0, qform=1, sform=1, big_endian=False):
    e = ">" if big_endian else "<"
    h = bytearray(352)
    struct.pack_into(e + "i", h, 0, 348)
    struct.pack_into(e + "8h", h, 40, 3, N, N, N, 1, 1, 1, 1)
    struct.pack_into(e + "hh", h, 70, datatype, bitpix)
    struct.pack_into(e + "8f", h, 76, 1.0, 0.5, 0.5, 1.25, 1, 1, 1, 1)
    struct.pack_into(e + "f", h, 108, 352.0)
    struct.pack_into(e + "ff", h, 112, slope, inter)
    struct.pack_into(e + "hh", h, 252, qform, sform)
    struct.pack_into(e + "6f", h, 256, 0.0, 0.0, 1.0, 10.0, 20.0, 30.0)  # quaternion: 180 degrees about z
    struct.pack_into(e + "12f", h, 280, -0.5, 0, 0, 10, 0, -0.5, 0, 20, 0, 0, 1.25, 30)
    h[344:348] = b"n+1\0"
    return bytes(h) + (data if data is not None else int16_bytes(big_endian))


def nifti_seeds(out):
    write(out, "nifti", "int16.nii", nifti())
    write(out, "nifti", "int16_be_qform.nii", nifti(sform=0, big_endian=True))
    floats = struct.pack("<%df" % len(VOXELS), *[float(v) for v in VOXELS])
    write(out, "nifti", "float_slope.nii", nifti(16, 32, floats, slope=2.0, inter=-1024.0, qform=0))
    write(out, "nifti", "uint8_analyze.nii", nifti(2, 8, bytes(range(64)), qform=0, sform=0))
    write(out, "nifti", "int16.nii.gz", gzip.compress(nifti()))


def vti_seeds(out):
    head = ('<?xml version="1.0"?>\n<VTKFile type="ImageData" version="1.0" byte_order="LittleEndian" '
            'header_type="UInt64">\n  <ImageData WholeExtent="0 3 0 3 0 3" Origin="-1 -2 -3" Spacing="0.5 0.5 1.25" '
            'Direction="1 0 0 0 1 0 0 0 1">\n    <Piece Extent="0 3 0 3 0 3">\n      <PointData Scalars="ct">\n')
    ascii_array = '        <DataArray type="Int16" Name="ct" format="ascii">%s</DataArray>\n' % " ".join(map(str, VOXELS))
    tail = "      </PointData>\n      <CellData/>\n    </Piece>\n  </ImageData>\n"
    write(out, "vti", "ascii.vti", head + ascii_array + tail + "</VTKFile>\n")
    raw = int16_bytes()
    appended = '        <DataArray type="Int16" Name="ct" format="appended" offset="0"/>\n'
    write(out, "vti", "appended.vti", (head + appended + tail + '  <AppendedData encoding="raw">\n   _').encode()
          + struct.pack("<Q", len(raw)) + raw + b"\n  </AppendedData>\n</VTKFile>\n")


def dicom_element(group, element, vr, value):
    if isinstance(value, str):
        value = value.encode()
        if len(value) % 2:
            value += b"\0" if vr == "UI" else b" "
    if vr in ("OB", "OW", "SQ", "UN", "UT"):
        return struct.pack("<HH2sHI", group, element, vr.encode(), 0, len(value)) + value
    return struct.pack("<HH2sH", group, element, vr.encode(), len(value)) + value


def dicom_file(transfer_syntax="1.2.840.10008.1.2.1", bits=16, signed=True):
    us = lambda v: struct.pack("<H", v)  # noqa: E731
    sop_class, sop_instance = "1.2.840.10008.5.1.4.1.1.2", "1.2.826.0.1.3680043.2.1125.1.1"
    meta = (dicom_element(2, 1, "OB", b"\0\1") + dicom_element(2, 2, "UI", sop_class)
            + dicom_element(2, 3, "UI", sop_instance) + dicom_element(2, 0x10, "UI", transfer_syntax)
            + dicom_element(2, 0x12, "UI", "1.2.826.0.1.3680043.2.1125.0"))
    meta = dicom_element(2, 0, "UL", struct.pack("<I", len(meta))) + meta
    pixels = int16_bytes() if bits == 16 else bytes(range(64))
    data = b"".join([
        dicom_element(0x0008, 0x0016, "UI", sop_class),
        dicom_element(0x0008, 0x0018, "UI", sop_instance),
        dicom_element(0x0008, 0x0060, "CS", "CT"),
        dicom_element(0x0008, 0x103E, "LO", "fuzz seed"),
        dicom_element(0x0018, 0x0050, "DS", "1.25"),
        dicom_element(0x0020, 0x000D, "UI", "1.2.826.0.1.3680043.2.1125.2"),
        dicom_element(0x0020, 0x000E, "UI", "1.2.826.0.1.3680043.2.1125.3"),
        dicom_element(0x0020, 0x0013, "IS", "1"),
        dicom_element(0x0020, 0x0032, "DS", "-1\\-2\\-3"),
        dicom_element(0x0020, 0x0037, "DS", "1\\0\\0\\0\\1\\0"),
        dicom_element(0x0028, 0x0002, "US", us(1)),
        dicom_element(0x0028, 0x0004, "CS", "MONOCHROME2"),
        dicom_element(0x0028, 0x0010, "US", us(8 if bits == 16 else 8)),
        dicom_element(0x0028, 0x0011, "US", us(4)),
        dicom_element(0x0028, 0x0030, "DS", "0.5\\0.5"),
        dicom_element(0x0028, 0x0100, "US", us(bits)),
        dicom_element(0x0028, 0x0101, "US", us(bits)),
        dicom_element(0x0028, 0x0102, "US", us(bits - 1)),
        dicom_element(0x0028, 0x0103, "US", us(1 if signed else 0)),
        dicom_element(0x0028, 0x1052, "DS", "-1024"),
        dicom_element(0x0028, 0x1053, "DS", "1"),
        dicom_element(0x7FE0, 0x0010, "OW", pixels[: 8 * 4 * bits // 8]),
    ])
    return b"\0" * 128 + b"DICM" + meta + data


def dicom_seeds(out):
    write(out, "dicom", "int16.dcm", dicom_file())
    write(out, "dicom", "uint8.dcm", dicom_file(bits=8, signed=False))
    write(out, "dicom", "implicit_syntax_named.dcm", dicom_file("1.2.840.10008.1.2"))


def tiff_file(bits=16, sample_format=1, big_endian=False, width=4, height=4):
    e = ">" if big_endian else "<"
    bytes_per = bits // 8
    pixels = bytes((v * 13) % 256 for v in range(width * height * bytes_per))
    entries = [(256, 3, 1, width), (257, 3, 1, height), (258, 3, 1, bits), (259, 3, 1, 1), (262, 3, 1, 1),
               (273, 4, 1, 0), (277, 3, 1, 1), (278, 3, 1, height), (279, 4, 1, len(pixels)),
               (339, 3, 1, sample_format)]
    ifd_size = 2 + 12 * len(entries) + 4
    data_offset = 8 + ifd_size
    ifd = struct.pack(e + "H", len(entries))
    for tag, typ, count, value in entries:
        if tag == 273:
            value = data_offset
        if typ == 3:
            ifd += struct.pack(e + "HHIHH", tag, typ, count, value, 0)
        else:
            ifd += struct.pack(e + "HHII", tag, typ, count, value)
    ifd += struct.pack(e + "I", 0)
    return (b"MM\0*" if big_endian else b"II*\0") + struct.pack(e + "I", 8) + ifd + pixels


def tiff_seeds(out):
    write(out, "tiff", "uint16.tif", tiff_file())
    write(out, "tiff", "int16_be.tif", tiff_file(16, 2, True))
    write(out, "tiff", "uint8.tif", tiff_file(8))
    write(out, "tiff", "float32.tif", tiff_file(32, 3))


def sidecar_seeds(out):
    full = {"dims": [4, 4, 4], "spacing": [0.5, 0.5, 1.25], "origin": [-1, -2, -3],
            "direction": [1, 0, 0, 0, 1, 0, 0, 0, 1], "scalar_type": "int16", "endian": "little",
            "header_bytes": 0, "rescale_slope": 1, "rescale_intercept": -1024}
    write(out, "raw_sidecar", "full.json", json.dumps(full, indent=1))
    write(out, "raw_sidecar", "minimal.json", json.dumps({"dims": [8, 4, 4], "spacing": [1, 1, 1],
                                                          "scalar_type": "uint8"}))
    write(out, "raw_sidecar", "header_bytes.json", json.dumps({"dims": [2, 2, 2], "spacing": [1, 1, 1],
                                                               "scalar_type": "float32", "endian": "big",
                                                               "header_bytes": 96}))


def text_seeds(out):
    write(out, "slicer_markups", "points.mrk.json", json.dumps({
        "@schema": "https://raw.githubusercontent.com/slicer/slicer/master/Modules/Loadable/Markups/Resources/Schema/"
                   "markups-schema-v1.0.0.json#",
        "markups": [{"type": "Fiducial", "coordinateSystem": "LPS", "controlPoints": [
            {"id": "1", "label": "l_humerus", "position": [1.5, -2.0, 3.25]},
            {"id": "2", "label": "l_elbow", "position": [10, 20, 30]}]},
            {"type": "Fiducial", "coordinateSystem": "RAS", "controlPoints": [
                {"label": "r_wrist", "position": [-4, 5, 6e1]}]}]}, indent=1))
    write(out, "slicer_markups", "points.fcsv",
          "# Markups fiducial file version = 4.10\n# CoordinateSystem = 0\n"
          "# columns = id,x,y,z,ow,ox,oy,oz,vis,sel,lock,label,desc,associatedNodeID\n"
          "vtkMRMLMarkupsFiducialNode_0,1.5,-2,3.25,0,0,0,1,1,1,0,l_humerus,,\n"
          "vtkMRMLMarkupsFiducialNode_1,10,20,30,0,0,0,1,1,1,0,l_elbow,a note,vtkMRMLScalarVolumeNode1\n")
    rows = "time,frame,tip_x,tip_y,tip_z,elbow.x,elbow.y,elbow.z\n"
    for f in range(5):
        rows += "%g,%d,%g,%g,%g,%s,%s,%s\n" % (f / 100.0, f, f, 2 * f, -f, "" if f == 2 else f + 0.5, "" if f == 2 else 1,
                                               "" if f == 2 else 2)
    write(out, "marker_csv", "markers.csv", rows)
    write(out, "marker_csv", "markers_colon.csv", "time_s,a:X,a:Y,a:Z\n0,1,2,3\n0.5,1,2,3.5\n1,1,2,4\n\n")
    pts = [(0, 0, 0), (10, 0, 0), (0, 10, 0), (0, 0, 10)]
    tris = [(0, 2, 1), (0, 1, 3), (0, 3, 2), (1, 2, 3)]
    vtp = ('<?xml version="1.0"?>\n<VTKFile type="PolyData" version="1.0" byte_order="LittleEndian" '
           'header_type="UInt64">\n<PolyData>\n<FieldData><Array type="String" Name="frame" NumberOfTuples="1" '
           'format="ascii">76 80 83 0</Array></FieldData>\n'
           '<Piece NumberOfPoints="4" NumberOfVerts="0" NumberOfLines="0" NumberOfStrips="0" NumberOfPolys="4">\n'
           '<PointData><DataArray type="Float32" Name="weight_l_humerus" format="ascii">0 0.25 0.5 1</DataArray>'
           '</PointData>\n<Points><DataArray type="Float64" NumberOfComponents="3" format="ascii">%s</DataArray>'
           '</Points>\n<Polys><DataArray type="Int64" Name="connectivity" format="ascii">%s</DataArray>'
           '<DataArray type="Int64" Name="offsets" format="ascii">3 6 9 12</DataArray></Polys>\n'
           '</Piece>\n</PolyData>\n</VTKFile>\n' % (" ".join("%g %g %g" % p for p in pts),
                                                      " ".join("%d %d %d" % t for t in tris)))
    write(out, "vtp", "tetrahedron.vtp", vtp)
    msh = ("$MeshFormat\n4.1 0 8\n$EndMeshFormat\n$PhysicalNames\n2\n2 1 \"skin\"\n3 2 \"patagium\"\n"
           "$EndPhysicalNames\n$Entities\n0 0 1 1\n1 0 0 0 10 10 10 1 1 0\n1 0 0 0 10 10 10 1 2 1 1\n$EndEntities\n"
           "$Nodes\n1 4 1 4\n3 1 0 4\n1\n2\n3\n4\n0 0 0\n10 0 0\n0 10 0\n0 0 10\n$EndNodes\n"
           "$Elements\n2 2 1 2\n2 1 2 1\n2 1 2 3\n3 1 4 1\n1 1 2 3 4\n$EndElements\n")
    write(out, "gmsh_msh", "tet.msh", msh)
    dat = ("\n displacements (vx,vy,vz) for set NALL and time  0.5000000E+00\n\n"
           "         2  2.500000E-01  0.000000E+00 -1.000000E-03\n"
           "         1  0.000000E+00  0.000000E+00  0.000000E+00\n\n"
           " forces (fx,fy,fz) for set NALL and time  0.5000000E+00\n\n"
           "         1 -4.271661E-01 -4.319878E-01  0.123456-100\n"
           "         2  4.271661E-01  0.000000E+00  0.000000E+00\n\n"
           " total force (fx,fy,fz) for set XMAX and time  0.5000000E+00\n\n"
           "        4.271661E-01  0.000000E+00  0.000000E+00\n\n"
           " displacements (vx,vy,vz) for set NALL and time  0.2000000E+01\n\n"
           "         1  0.000000E+00  0.000000E+00  0.000000E+00\n"
           "         2  1.000000E+00  0.000000E+00  0.000000E+00\n")
    write(out, "calculix_dat", "job.dat", dat)


def materials_seeds(out):
    """Small variants of configs/materials/patagium.yaml (which fuzz_corpus.sh adds as it is): the YAML forms a
    user may write (flow maps, anchors, quoting, a second document) and the refusals (units, keys, numbers)."""
    write(out, "patagium_materials", "flow.yaml",
          "units: mm, N, MPa\nSKIN: {mu_mpa: 0.2, k_mpa: 10, source: '[E] skin'}\n"
          "LIG_ELASTIC: {mu_mpa: 0.333, k_mpa: 16.7, source: '[E] elastic'}\n"
          "LIG_COLLAGEN: {mu_mpa: 100, k_mpa: 5e3, source: '[E] collagen'}\n")
    write(out, "patagium_materials", "anchors.yaml",
          "units: \"mm,N,MPa\"\nSKIN: &soft\n  mu_mpa: +0.2\n  k_mpa: 1.0e+1\n  source: &why \"[E] estimate\"\n"
          "LIG_ELASTIC: *soft\nLIG_COLLAGEN:\n  mu_mpa: 100.0\n  k_mpa: 5000\n  source: *why\n---\nunits: m\n")
    write(out, "patagium_materials", "refused_units_keys.yaml",
          "units: [mm, N, MPa]\nSKIN:\n  mu_mpa: 0.2\n  mu_mpa: 0.3\n  E_mpa: 1\n  source: ''\n"
          "LIG_ELASTIC: 3\nLIGCOLLAGEN: {}\n? [a, b]\n: c\n")
    write(out, "patagium_materials", "refused_numbers.yaml",
          "units: mm, N, MPa\nSKIN: {mu_mpa: 1e-320, k_mpa: 1e999, source: x}\n"
          "LIG_ELASTIC: {mu_mpa: .inf, k_mpa: 0x1A, source: y}\nLIG_COLLAGEN: {mu_mpa: -1, k_mpa: 12abc, source: [z]}\n")


def main():
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    out = sys.argv[1]
    for make in (nrrd_seeds, metaimage_seeds, nifti_seeds, vti_seeds, dicom_seeds, tiff_seeds, sidecar_seeds,
                 text_seeds, materials_seeds):
        make(out)


if __name__ == "__main__":
    main()
