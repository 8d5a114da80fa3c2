"""Numbers in messages are rounded to what they mean."""

from pcvcc.errors import point_text


def test_a_point_prints_to_the_micrometre_and_solver_noise_as_zero():
    assert point_text([0.9471871234, -1.0231e-10, 1.18678e-10]) == "[0.947187, 0, 0]"
    assert point_text([1.5, 0.0, -0.3]) == "[1.5, 0, -0.3]"
    assert point_text([0.94712, -0.0004, 0.3125], resolution=1e-3) == "[0.947, 0, 0.312]"
