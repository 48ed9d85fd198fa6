"""Anti-aliased edges against a supersampled reference (#28): ``render.samples`` passes at
``model.sampling``'s offsets, averaged in linear light, held to the bounds the issue states
against the reference's 256-sample image on a sphere and on a comb of 1-pixel bars."""

from __future__ import annotations

import numpy as np
import pytest

import phongview
from phongview.geometry import shapes
from phongview.model.reference import render_reference, render_reference_samples
from phongview.model.sampling import jitter_matrix, sample_offsets

CASES = {
    "sphere": (shapes.icosphere(3), phongview.Camera(position=(0.3, 0.2, 3.2))),
    "comb": (shapes.comb(), phongview.Camera(position=(0.0, 0.0, 3.0))),
}


def _scene(camera, **render):
    settings = {"width": 96, "height": 72, "msaa": 0, "background": (0.05, 0.05, 0.06),
                **render}
    return phongview.Scene(camera=camera, render=phongview.RenderSettings(**settings))


def test_the_pattern_is_stratified_and_fixed():
    points = sample_offsets(64)
    assert points.shape == (64, 2) and ((points >= 0) & (points < 1)).all()
    for columns in (1, 2, 4, 8, 16, 32, 64):  # every elementary interval holds one sample
        rows = 64 // columns
        cells = (points[:, 0] * columns).astype(int) * rows + (points[:, 1] * rows).astype(int)
        assert len(np.unique(cells)) == 64
    assert np.array_equal(points, sample_offsets(64))
    assert np.array_equal(sample_offsets(1), [[0.5, 0.5]])


def test_a_pass_at_an_offset_is_the_reference_at_that_offset(gl):
    mesh, camera = CASES["comb"]
    scene = _scene(camera)
    for offset in ((0.5, 0.5), (0.1, 0.8), (0.49, 0.5), (0.93, 0.07)):
        gl.jitter = offset
        try:
            image = gl.render(scene, mesh)
        finally:
            gl.jitter = None
        ref = render_reference(scene, mesh, jitter=offset).rgba
        assert np.abs(image.astype(int) - ref.astype(int)).max() <= 1, offset


def test_the_jitter_moves_the_image_by_the_offset():
    m = jitter_matrix((0.75, 0.25), 100, 50)
    point = m @ np.array([0.0, 0.0, 0.5, 2.0])  # clip space, w = 2
    assert point[0] / point[3] == pytest.approx(-0.005)  # a quarter pixel left in NDC
    assert point[1] / point[3] == pytest.approx(0.01)


@pytest.mark.parametrize("name", sorted(CASES))
def test_64_samples_against_the_256_sample_reference(gl, name):
    mesh, camera = CASES[name]
    ref, coverage = render_reference_samples(_scene(camera), mesh, 256)
    image = gl.render(_scene(camera, samples=64), mesh)
    diff = np.abs(image[..., :3].astype(int) - ref[..., :3].astype(int)).max(axis=-1)
    silhouette = (coverage > 0) & (coverage < 1)
    assert silhouette.sum() > 100
    assert diff.max() <= 8
    assert (diff <= 2).mean() >= 0.995
    assert diff[silhouette].mean() <= 1.5
    one = gl.render(_scene(camera), mesh)  # and without: far off at the silhouette
    assert np.abs(one[..., :3].astype(int) - ref[..., :3].astype(int)).max(-1)[
        silhouette].mean() > 5


def test_samples_keep_a_transparent_backgrounds_coverage(gl):
    mesh, camera = CASES["sphere"]
    image = gl.render(_scene(camera, samples=16, transparent=True), mesh)
    alpha = image[..., 3]
    assert alpha[0, 0] == 0 and alpha[36, 48] == 255
    assert ((alpha > 0) & (alpha < 255)).sum() > 100  # partial coverage at the silhouette
