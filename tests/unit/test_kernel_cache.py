"""The numba cache directory is keyed by the kernel sources (fragdem.kernels.options)."""

import shutil
from pathlib import Path

import fragdem
from fragdem.kernels.options import KERNEL_PACKAGES, kernel_cache_dir


def test_cache_directory_changes_when_any_kernel_module_changes(tmp_path, monkeypatch):
    """Reference: options.py docstring. numba checks a cached kernel against its own file only,
    so a change in a callee module (here contact/springs.py, called by the step through the contact kernels) must move
    the cache to a new directory; an unrelated module (deck) must not."""
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path / "cache"))
    package = Path(fragdem.__file__).resolve().parent
    copy = tmp_path / "fragdem"
    for sub in KERNEL_PACKAGES + ("deck",):
        shutil.copytree(package / sub, copy / sub, ignore=shutil.ignore_patterns("__pycache__"))
    first = kernel_cache_dir(copy)
    assert first.parent == tmp_path / "cache" and first.name.startswith("kernels-")
    (copy / "deck" / "models.py").write_text("# edited\n", encoding="utf-8")
    assert kernel_cache_dir(copy) == first
    springs = copy / "contact" / "springs.py"
    springs.write_text(springs.read_text(encoding="utf-8") + "\n# edited\n", encoding="utf-8")
    assert kernel_cache_dir(copy) != first
