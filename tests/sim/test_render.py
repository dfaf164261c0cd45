"""The sky renderer and its stars: geometry to a hundredth of a pixel, photometry, noise, binning,
and a synthetic field that looks the same on every visit."""

import datetime as dt
import math

import numpy as np
import pytest

from host.guiding.stars import background, centroid, detect
from sim import stars
from sim.render import ARCSEC, CameraModel, _add_stars, project, render

WHEN = dt.datetime(2026, 12, 13, 20, 0, tzinfo=dt.UTC)
RA0, DEC0 = math.radians(83.8), math.radians(-5.4)        # Orion's sword


def test_pixel_convention_and_psf_integral():
    img = np.zeros((40, 40))
    _add_stars(img, np.array([12.0, 25.37]), np.array([20.0, 9.81]), np.array([1e5, 1e5]), 1.1)
    for x, y in ((12.0, 20.0), (25.37, 9.81)):
        s = centroid(img, x, y, radius=8, bg=(0.0, 1.0))
        assert abs(s.x - x) < 0.01 and abs(s.y - y) < 0.01       # pixel (i, j) is centred at (i, j)
    assert img[12, 20] == img.max() and img.sum() == pytest.approx(2e5, rel=1e-3)


def test_catalogue_star_lands_where_projected():
    cam = CameraModel(jitter_arcsec_2s=0.0, read_noise_e=0.5, sky_mag_arcsec2=25.0, hot_fraction=0.0)
    img = render(cam, [(RA0, DEC0, 0.3)], 10.0, WHEN, rng=np.random.default_rng(3))
    r, d, m, ids = stars.field(RA0, DEC0, cam.fov_radius, cam.limit_mag, WHEN)
    x, y, _ = project(r, d, RA0, DEC0, 0.3)
    px = (cam.width - 1) / 2 + x / (cam.scale_arcsec * ARCSEC)
    py = (cam.height - 1) / 2 - y / (cam.scale_arcsec * ARCSEC)
    found = 0
    bg = background(img)
    for s in detect(img, sigma=20, saturation=0.9 * cam.full_well_e):
        if s.saturated or s.flux < 5000:                     # photon noise of the centroid < 0.01 px
            continue
        dist = np.hypot(px - s.x, py - s.y)
        k = int(np.argmin(dist))
        isolated = np.sort(dist)[1] > 10                     # no other star within 10 px
        if dist[k] < 1 and isolated:
            assert abs(px[k] - s.x) < 0.05 and abs(py[k] - s.y) < 0.05, (m[k], ids[k], px[k] - s.x, py[k] - s.y)
            found += 1
    assert found >= 6 and bg[0] == pytest.approx(cam.offset_adu, abs=3)


def test_photometry_noise_and_binning():
    cam = CameraModel(hot_fraction=0.0, dark_e_s=0.0, read_noise_e=3.0)
    dark = render(cam, [(RA0, DEC0, 0.0)], 1.0, WHEN, light=False, rng=np.random.default_rng(1))
    assert np.std(dark) == pytest.approx(3.0, rel=0.05) and np.mean(dark) == pytest.approx(100, abs=0.1)
    flat = CameraModel(hot_fraction=0.0, dark_e_s=0.0, read_noise_e=0.0, sky_mag_arcsec2=12.0, limit_mag=0.0,
                       synthetic=False)
    a = render(flat, [(RA0, DEC0, 0.0)], 1.0, WHEN, rng=np.random.default_rng(2)).astype(float) - 100
    sky = flat.electrons_s(12.0) * flat.scale_arcsec ** 2
    assert np.mean(a) == pytest.approx(sky, rel=0.01) and np.var(a) == pytest.approx(sky, rel=0.05)  # Poisson
    b = render(flat, [(RA0, DEC0, 0.0)], 1.0, WHEN, bin_xy=2, sub=(10, 20, 50, 40),
               rng=np.random.default_rng(2)).astype(float) - 100
    assert b.shape == (50, 40) and np.mean(b) == pytest.approx(4 * sky, rel=0.01)      # charge binning
    hot = CameraModel()
    d2 = render(hot, [(RA0, DEC0, 0.0)], 10.0, WHEN, light=False, rng=np.random.default_rng(4))
    hx, hy = hot.hot_pixels()
    assert np.median(d2[hx, hy]) > 100 + 0.9 * 3000 and np.median(d2) < 102


def test_synthetic_field_is_the_same_on_every_visit_and_as_dense_as_stated():
    a = stars.synthetic(RA0, DEC0, math.radians(1.0), 14.0)
    stars._cell.cache_clear()
    b = stars.synthetic(RA0, DEC0, math.radians(1.0), 14.0)
    assert len(a[0]) > 100 and all(np.array_equal(x, y) for x, y in zip(a, b))
    area = 2 * math.pi * (1 - math.cos(math.radians(1.0))) * (180 / math.pi) ** 2
    want = area * (3.0 * 10 ** (0.38 * 5) - 3.0)
    assert len(a[0]) == pytest.approx(want, rel=0.2)
    c = stars.synthetic(RA0 + 0.5, DEC0, math.radians(1.0), 14.0)
    assert not np.array_equal(np.sort(a[2])[:20], np.sort(c[2])[:20])


def test_hipparcos_field_of_the_finder_and_proper_motion():
    r, d, m, ids = stars.field(RA0, DEC0, math.radians(3.1), 9.0, WHEN, with_synthetic=False)
    assert 30 <= len(r) <= 300 and (ids >= 0).all()
    # Barnard's star (HIP 87937, 10.4"/yr): its catalogue place of 1991.25 is 6' from today's
    h = stars.hipparcos()
    k = int(np.argmin(np.abs(h["ra"] - math.radians(269.4540)) + np.abs(h["dec"] - math.radians(4.6683))))
    ra_t, dec_t = stars.apparent_of_icrs(h["ra"][k:k + 1], h["dec"][k:k + 1], WHEN, h["pmra"][k:k + 1],
                                         h["pmde"][k:k + 1])
    ra_0, dec_0 = stars.apparent_of_icrs(h["ra"][k:k + 1], h["dec"][k:k + 1], WHEN)
    moved = math.degrees(math.acos(math.sin(dec_t[0]) * math.sin(dec_0[0]) + math.cos(dec_t[0]) * math.cos(dec_0[0])
                                   * math.cos(ra_t[0] - ra_0[0]))) * 3600
    assert moved == pytest.approx(10.39 * (2026.95 - 1991.25), rel=0.02)
