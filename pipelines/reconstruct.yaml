# The main job (thesis ch. 4): CT in, HU statistics out. Later stages (masks, skin and skeleton
# surfaces, QA images) join this file as they land.
pipeline: reconstruct
description: CT volume to HU statistics and histogram (read, calibrate, summarise)
input: ../data_samples/phantom_sample/tucked/ct.nrrd
stages:
  load:
    format: auto          # nrrd, metaimage, nifti, vti, dicom (folder), tiff (folder or pattern), raw
  hu_statistics:
    bin_width_hu: 10      # HU per histogram bin
