"""numba's cached kernels are dropped when any kernel module's source changes."""

from hexleap.model.kernel_cache import invalidate_stale_cache


def _tree(tmp_path):
    (tmp_path / "__pycache__").mkdir()
    for name in ("a.py", "b.py"):
        (tmp_path / name).write_text(f"# {name}\n")
    cached = tmp_path / "__pycache__" / "a.kernel-1.py311.nbi"
    return cached


def test_a_changed_source_drops_every_cached_kernel_and_an_unchanged_one_keeps_them(tmp_path):
    cached = _tree(tmp_path)
    mods = ("a.py", "b.py")
    invalidate_stale_cache(tmp_path, mods)          # first stamp
    cached.write_text("compiled")
    assert not invalidate_stale_cache(tmp_path, mods) and cached.exists()
    (tmp_path / "b.py").write_text("# b.py, edited: a's kernels may inline b's\n")
    assert invalidate_stale_cache(tmp_path, mods) and not cached.exists()
    cached.write_text("recompiled")
    assert not invalidate_stale_cache(tmp_path, mods) and cached.exists()
