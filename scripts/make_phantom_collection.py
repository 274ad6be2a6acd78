#!/usr/bin/python3
"""Writes a small synthetic "patient" collection, so that collection backgrounds can be tried
and tested on a fresh machine: CT-like volumes in HU with a body mask each.

    /usr/bin/python3 scripts/make_phantom_collection.py OUT [--count N] [--size N] [--seed S]

Each phantom: air (-1000 HU) around an elliptic body of soft tissue (40 HU) with a smooth
texture (a low-pass Gaussian field, standard deviation 20 HU), a few organs (ellipsoids of
50-80 HU), fat (-100 HU) and vessels (tubes of 150-250 HU), in 1 mm cubes. Written as:

  OUT/phantom_NN.nii.gz and OUT/phantom_NN_mask.nii.gz   (NIfTI, with nibabel)
  OUT/phantom_NN.npy and OUT/phantom_NN_mask.npy          (every third phantom, as NPY)
  OUT/series_NN/slice_KKK.dcm, OUT/series_NN_mask.nii.gz  (the last phantom, a DICOM CT series
                                                           with RescaleSlope/Intercept, with
                                                           pydicom)

Every file goes to a temporary name first and is renamed once complete.
"""
import argparse
import os

import numpy as np


def smooth_noise(rng, shape, sigma):
    """A Gaussian random field of unit variance, low-passed by a Gaussian of `sigma` voxels."""
    white = rng.standard_normal(shape)
    freq = [np.fft.fftfreq(n) for n in shape]
    kz, ky, kx = np.meshgrid(*freq, indexing="ij")
    gain = np.exp(-2 * (np.pi * sigma) ** 2 * (kx ** 2 + ky ** 2 + kz ** 2))
    field = np.real(np.fft.ifftn(np.fft.fftn(white) * gain))
    return field / field.std()


def phantom(rng, n):
    """(hu, mask) arrays of shape (z, y, x)."""
    z, y, x = np.meshgrid(*(np.arange(n) - (n - 1) / 2,) * 3, indexing="ij")
    a, b = 0.46 * n * rng.uniform(0.9, 1.0), 0.36 * n * rng.uniform(0.85, 1.0)
    body = (x / a) ** 2 + (y / b) ** 2 <= 1
    hu = np.where(body, 40.0, -1000.0)
    hu += np.where(body, 20.0 * smooth_noise(rng, (n, n, n), 3.0), 0.0)
    fat = body & ((x / a) ** 2 + (y / b) ** 2 > 0.8)
    hu[fat] = -100.0 + 10.0 * rng.standard_normal(fat.sum())
    for _ in range(3):  # organs
        c = rng.uniform(-0.3, 0.3, 3) * n
        r = rng.uniform(0.08, 0.18, 3) * n
        organ = (((x - c[0]) / r[0]) ** 2 + ((y - c[1]) / r[1]) ** 2 +
                 ((z - c[2]) / r[2]) ** 2 <= 1) & body
        hu[organ] += rng.uniform(10, 40)
    for _ in range(4):  # vessels along z
        c = rng.uniform(-0.3, 0.3, 2) * n
        vessel = ((x - c[0]) ** 2 + (y - c[1]) ** 2 <= (rng.uniform(1.5, 3.5)) ** 2) & body
        hu[vessel] = rng.uniform(150, 250)
    return hu.astype(np.float32), body.astype(np.uint8)


def replace_atomically(path, write):
    temporary = os.path.join(os.path.dirname(path), "." + os.path.basename(path) + ".tmp")
    write(temporary)
    os.replace(temporary, path)


def save_nifti(path, volume):
    import nibabel as nib

    # NIfTI's first index is x: (z, y, x) -> (x, y, z); 1 mm voxels.
    image = nib.Nifti1Image(np.ascontiguousarray(volume.transpose(2, 1, 0)), np.eye(4))
    image.header.set_xyzt_units("mm")
    replace_atomically(path, lambda name: nib.save(image, name + ".nii.gz") or
                       os.replace(name + ".nii.gz", name))


def save_npy(path, volume):
    def write(name):
        with open(name, "wb") as f:
            np.save(f, volume)
            f.flush()
            os.fsync(f.fileno())
    replace_atomically(path, write)


def save_dicom_series(directory, hu, slice_mm=1.0, pixel_mm=1.0, series_uid=None):
    """One CT slice per file: stored int16 = HU + 1024, RescaleIntercept -1024."""
    import pydicom
    from pydicom.dataset import FileDataset, FileMetaDataset
    from pydicom.uid import ExplicitVRLittleEndian, generate_uid

    os.makedirs(directory, exist_ok=True)
    series_uid = series_uid or generate_uid()
    study_uid = generate_uid()
    nz, ny, nx = hu.shape
    for k in range(nz):
        meta = FileMetaDataset()
        meta.MediaStorageSOPClassUID = pydicom.uid.CTImageStorage
        meta.MediaStorageSOPInstanceUID = generate_uid()
        meta.TransferSyntaxUID = ExplicitVRLittleEndian
        ds = FileDataset(None, {}, file_meta=meta, preamble=b"\0" * 128)
        ds.SOPClassUID = meta.MediaStorageSOPClassUID
        ds.SOPInstanceUID = meta.MediaStorageSOPInstanceUID
        ds.Modality = "CT"
        ds.StudyInstanceUID = study_uid
        ds.SeriesInstanceUID = series_uid
        ds.PatientName = "Phantom"
        ds.InstanceNumber = k + 1
        ds.Rows, ds.Columns = ny, nx
        ds.PixelSpacing = [pixel_mm, pixel_mm]
        ds.SliceThickness = slice_mm
        ds.ImageOrientationPatient = [1, 0, 0, 0, 1, 0]
        ds.ImagePositionPatient = [0.0, 0.0, k * slice_mm]
        ds.SamplesPerPixel = 1
        ds.PhotometricInterpretation = "MONOCHROME2"
        ds.BitsAllocated, ds.BitsStored, ds.HighBit = 16, 16, 15
        ds.PixelRepresentation = 1
        ds.RescaleIntercept, ds.RescaleSlope = -1024, 1
        # DICOM row 0 is the image's top: our j counts rows from the bottom.
        stored = np.round(hu[k, ::-1, :] + 1024).astype(np.int16)
        ds.PixelData = stored.tobytes()
        ds.is_little_endian, ds.is_implicit_VR = True, False
        path = os.path.join(directory, f"slice_{k:03d}.dcm")
        replace_atomically(path, lambda name: ds.save_as(name, write_like_original=False))


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("out")
    ap.add_argument("--count", type=int, default=4)
    ap.add_argument("--size", type=int, default=80)
    ap.add_argument("--seed", type=int, default=1)
    a = ap.parse_args()
    os.makedirs(a.out, exist_ok=True)
    rng = np.random.default_rng(a.seed)
    for p in range(a.count):
        hu, mask = phantom(rng, a.size)
        name = os.path.join(a.out, f"phantom_{p:02d}")
        if p == a.count - 1 and a.count > 1:
            save_dicom_series(os.path.join(a.out, f"series_{p:02d}"), hu)
            save_nifti(os.path.join(a.out, f"series_{p:02d}_mask.nii.gz"), mask)
        elif p % 3 == 2:
            save_npy(name + ".npy", hu)
            save_npy(name + "_mask.npy", mask)
        else:
            save_nifti(name + ".nii.gz", hu)
            save_nifti(name + "_mask.nii.gz", mask)
    print(f"wrote {a.count} phantoms of {a.size}^3 voxels to {a.out}")


if __name__ == "__main__":
    main()
