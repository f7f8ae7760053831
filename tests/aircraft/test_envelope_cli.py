"""`flightworthy envelope` (pipeline/cli/envelope.py, pipeline/plots/envelope.py) end to end on the aerosonde:
the table by default (--altitudes-m to pick levels), one altitude with --altitude-m, progress on stderr only."""

from __future__ import annotations

import json

import pytest

from pipeline.cli.main import main


@pytest.mark.jsbsim
@pytest.mark.slow
def test_table_sweep_writes_json_and_png_with_progress_on_stderr(tmp_path, capsys):
    assert main(["envelope", "aerosonde", "--altitudes-m", "1000", "0", "--out", str(tmp_path)]) == 0
    out, err = capsys.readouterr()
    assert out.splitlines() == [str(tmp_path / "envelope.json"), str(tmp_path / "envelope.png")]
    assert [line.split(":")[0] for line in err.splitlines()] == ["envelope aerosonde"] * 3  # ceiling, two levels
    payload = json.loads((tmp_path / "envelope.json").read_text())
    raw = payload["table_measured"]
    assert raw["altitude_m"] == [0.0, 1000.0]
    assert raw["service_ceiling_m"] == payload["service_ceiling"]["service_ceiling_m"] == 8000.0
    assert payload["service_ceiling"]["capped"] is True
    assert raw["max_climb_deg"][1] == pytest.approx(payload["shipped_table_measured"]["max_climb_deg"][2], abs=0.3)
    with_margins = payload["table_with_margins"]
    assert len(with_margins["min_turn_radius_m"]) == 2 and with_margins["max_lateral_deviation_m"] == 25.0
    assert payload["envelope_table_toml"].startswith("[envelope_table]")
    assert "altitude_m = [0.0, 1000.0]" in payload["envelope_table_toml"]
    assert (tmp_path / "envelope.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.jsbsim
@pytest.mark.slow
def test_one_altitude_sweep_as_before(tmp_path, capsys):
    assert main(["envelope", "aerosonde", "--altitude-m", "1000", "--out", str(tmp_path)]) == 0
    assert capsys.readouterr().err == ""
    payload = json.loads((tmp_path / "envelope.json").read_text())
    assert payload["altitude_m"] == 1000.0
    assert payload["measured"]["max_climb_deg"] == pytest.approx(payload["shipped_measured"]["max_climb_deg"], abs=0.3)
    assert payload["envelope_with_margins"]["max_vertical_deviation_m"] == 15.0
    assert (tmp_path / "envelope.png").stat().st_size > 10_000


def test_altitude_and_altitudes_exclude_each_other(tmp_path, capsys):
    with pytest.raises(SystemExit) as caught:
        main(["envelope", "aerosonde", "--altitude-m", "1000", "--altitudes-m", "0", "1000", "--out", str(tmp_path)])
    assert caught.value.code == 2 and "not allowed with argument" in capsys.readouterr().err


def test_bad_altitudes_are_refused_before_any_trim(tmp_path, capsys):
    for bad in (["--altitude-m", "-5"], ["--altitudes-m", "0", "1e9"], ["--altitudes-m", "1000", "x"]):
        with pytest.raises(SystemExit) as caught:
            main(["envelope", "aerosonde", *bad, "--out", str(tmp_path)])
        assert caught.value.code == 2 and "expected an altitude" in capsys.readouterr().err
    assert main(["envelope", "aerosonde", "--altitudes-m", "1000", "1000", "--out", str(tmp_path)]) == 2
    assert "--altitudes-m: give each level once, got 1000 1000" in capsys.readouterr().err
    assert not (tmp_path / "envelope.json").exists()
