"""The bridge's pointing state: points imported from a file, kept across restarts, moved with the board zero."""

import math

from host.mount.pointing_state import MAS2R, PointingState
from host.pointing.points_file import write_points
from sim.pointing_session import Session


def test_import_save_reload_and_frame_shift(tmp_path):
    s = Session()
    s.sync(*s.star_at(math.pi, math.radians(50)))
    pts = [s.point(r, d) for r, d in s.grid_stars(12)]
    f = tmp_path / "points.csv"
    write_points(str(f), pts)
    ps = PointingState(44.7277, str(tmp_path / "pointing.json"))
    ps.to_frame((1000, 2000))
    assert ps.import_points(str(f)) == 12
    assert ps.model.fit_result.n_points == 12 and ps.model.fit_result.rms_arcsec < 1.0
    again = PointingState(44.7277, str(tmp_path / "pointing.json"))      # a bridge restart
    assert len(again.points) == 12 and again.model.coef_arcsec == ps.model.coef_arcsec
    # the board's zero changed behind our back (a restart): points move, the next Sync re-zeroes
    before = again.points[0].axis1
    again.to_frame((1000 + 3600_000, 2000))
    assert abs(again.points[0].axis1 - before - 3600_000 * MAS2R) < 1e-12
    assert again.needs_rezero and again.wants_rezero()
    # a re-zero of our own moves the points but asks for nothing
    ours = PointingState(44.7277)
    ours.add(pts[0])
    ours.to_frame((0, 0))
    ours.to_frame((5, 5), ours=True)
    assert not ours.needs_rezero
