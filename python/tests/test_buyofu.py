"""The Python package against the demo data (always) and the shared public
datasets (``../shared/data`` beside the checkout: skipped with a reason when
absent, an error under CI=true)."""

import os
import pathlib

import numpy as np
import pytest

import buyofu

ROOT = pathlib.Path(__file__).resolve().parents[2]
SHARED = ROOT.parent / "shared" / "data"


@pytest.fixture(scope="module")
def demo(tmp_path_factory):
    return buyofu.demo(tmp_path_factory.mktemp("demo"))


def shared_data():
    if SHARED.is_dir():
        return SHARED
    if os.environ.get("CI") == "true":
        pytest.fail(f"CI=true but the shared data is missing at {SHARED}")
    pytest.skip(f"no shared data at {SHARED} (a fresh clone): real-data test skipped")


def test_search_hits_have_fields_and_frames(demo, tmp_path):
    hits = demo.search("mae geri", top=5)
    assert len(hits) == 5
    assert hits.words == ["mae", "geri"]
    h = hits[0]
    assert h.rank == 1 and isinstance(h.motion, int)
    assert "mae" in h.label and "geri" in h.label
    assert 0 <= h.strength <= 100
    x = h.frames()
    assert x.dtype == np.float32 and x.ndim == 3
    assert x.shape == (h.end_frame - h.start_frame + 1, 20, 3)
    assert np.isfinite(x).all()
    # Metres, y up: a standing body's head is well above its feet.
    names = demo.point_names(h.motion)
    head, foot = names.index("head"), names.index("l_ankle")
    assert (x[:, head, 1] - x[:, foot, 1]).mean() > 1.0
    take = h.take()
    assert take.id == h.take_id and take.fps > 0
    out = tmp_path / "clip.bvh"
    s = h.export(out)
    assert out.read_text().startswith("HIERARCHY") and s["frames"] == x.shape[0]
    with pytest.raises(buyofu.BuyofuError):
        h.export(out)  # exists: kept unless overwrite
    h.export(out, overwrite=True)


def test_scores_best_first_and_to_pandas(demo):
    hits = demo.search("jodan uke", top=8)
    scores = [h.score for h in hits]
    assert scores == sorted(scores, reverse=True) or all(h.tier for h in hits)
    pd = pytest.importorskip("pandas")
    df = hits.to_pandas()
    assert isinstance(df, pd.DataFrame) and len(df) == len(hits)
    assert {"motion", "name", "score", "strength"} <= set(df.columns)


def test_like_motions_words(demo):
    first = demo.search("gedan barai", top=1)[0]
    alike = demo.like(first.motion, top=3)
    assert len(alike) == 3 and all(h.motion != first.motion for h in alike)
    ms = demo.motions()
    assert ms and all("motion" in m and "name" in m for m in ms)
    assert any(m["motion"] == first.motion for m in ms)
    auto = demo.motions(auto=True)
    assert len(auto) > len(ms)
    w = demo.words()
    assert any(x["word"] == "geri" for x in w["words"])


def test_no_known_word_no_hits(demo):
    hits = demo.search("somersault")
    assert len(hits) == 0 and hits.classes == []


def test_errors_are_exceptions(demo, tmp_path):
    with pytest.raises(ValueError):
        demo.search("mae geri", top=0)
    with pytest.raises(ValueError):
        demo.search("mae geri", part="tail")
    with pytest.raises(ValueError):
        demo.search("mae geri", source="sometimes")
    with pytest.raises(ValueError):
        demo.search("mae geri", collections="nowhere")
    with pytest.raises(buyofu.StoreError):
        buyofu.open(tmp_path / "missing.db").search("kick")
    bad = tmp_path / "bad.bvh"
    bad.write_text("HIERARCHY\nROOT Hips\n{\n  OFFSET 0 0 x\n")
    db = buyofu.open(tmp_path / "new.db")
    with pytest.raises(buyofu.FormatError) as e:
        db.import_takes(bad)
    assert e.value.file == str(bad) and e.value.line == 4 and e.value.column > 0
    assert isinstance(e.value, buyofu.BuyofuError)
    # The refused import stored nothing.
    assert not (tmp_path / "new.db").exists() or db.motions() == []


def test_progress_is_called(tmp_path):
    data = tmp_path / "data"
    buyofu._native.synthesise(str(data), seed=3)
    seen = []
    db = buyofu.open(tmp_path / "p.db")
    db.import_takes([data], collection="demo", dataset="synth", progress=lambda d, t: seen.append(d))
    n = len(seen)
    assert n > 0
    db.train(progress=lambda d, t: seen.append((d, t)))
    steps = seen[n:]
    assert steps and all(0 <= d <= t for d, t in steps)
    assert [d for d, _ in steps] == sorted(d for d, _ in steps)


def test_shared_data_bandai_to_numpy(tmp_path):
    d = shared_data()
    db = buyofu.open(tmp_path / "bandai.db")
    s = db.import_takes(d / "bandai-namco" / "dataset-2", collection="bandai", dataset="bandai")
    assert s["takes_added"] == 420
    db.train(parts=["whole"])
    hits = db.search("walk", top=10)
    assert len(hits) == 10
    assert all("walk" in h.name for h in hits)
    x = hits[0].frames()
    assert x.shape[1:] == (20, 3) and x.shape[0] == hits[0].end_frame - hits[0].start_frame + 1
    # Bandai takes are 30 fps walks of a few metres: the waist travels.
    waist = db.point_names(hits[0].motion).index("waist")
    assert np.linalg.norm(x[-1, waist, [0, 2]] - x[0, waist, [0, 2]]) > 0.5
    assert hits.to_json()["hits"][0]["collection"] == "bandai"
