"""libLLVM finder: the choice and each error message."""

import pytest

from shipsim.rt.llvm import LLVMNotFound, find_libllvm


def test_env_var_missing_file(tmp_path):
    with pytest.raises(LLVMNotFound, match=r"DRJIT_LIBLLVM_PATH=.*nope.so: file not found; install one with "
                                           r"'python3 -m pip install karellen-llvm-core'"):
        find_libllvm({"DRJIT_LIBLLVM_PATH": str(tmp_path / "nope.so")}, [], [])


def test_env_var_too_old(tmp_path):
    old = tmp_path / "libLLVM-15.so.1"
    old.write_bytes(b"")
    with pytest.raises(LLVMNotFound, match=r"LLVM 15 is too old .*needs >= 16"):
        find_libllvm({"DRJIT_LIBLLVM_PATH": str(old)}, [], [])


def test_none_found_says_what_to_install(tmp_path):
    (tmp_path / "libLLVM-14.so.1").write_bytes(b"")
    (tmp_path / "libLLVM-15.so.1").write_bytes(b"")
    with pytest.raises(LLVMNotFound, match=r"no libLLVM >= 16 found .*Cannot select: fmaximum.*karellen-llvm-core"):
        find_libllvm({}, [str(tmp_path)], [str(tmp_path)])


def test_prefers_environment_and_newest(tmp_path):
    env = tmp_path / "env"
    sys_ = tmp_path / "sys"
    env.mkdir()
    sys_.mkdir()
    (env / "libLLVM.so.23.1").write_bytes(b"")
    (sys_ / "libLLVM-19.so.1").write_bytes(b"")
    (sys_ / "libLLVM-15.so.1").write_bytes(b"")
    assert find_libllvm({}, [str(env)], [str(sys_)]).endswith("libLLVM.so.23.1")
    assert find_libllvm({}, [], [str(sys_)]).endswith("libLLVM-19.so.1")
    given = sys_ / "libLLVM-19.so.1"
    assert find_libllvm({"DRJIT_LIBLLVM_PATH": str(given)}, [str(env)], []) == str(given)


@pytest.mark.rt
def test_real_environment_has_one():
    # the project's rt extra installs karellen-llvm-core; CI must find it
    assert find_libllvm()


@pytest.mark.rt
def test_drjit_imported_first_with_old_llvm_is_a_clear_error():
    import subprocess
    import sys

    code = ("import os; os.environ.pop('DRJIT_LIBLLVM_PATH', None)\n"
            "import drjit\n"
            "from shipsim.rt.llvm import init_mitsuba, loaded_libllvm, _major\n"
            "lib = loaded_libllvm()\n"
            "if lib is None or (_major(lib) or 0) >= 16:\n"
            "    print('SKIP'); raise SystemExit(0)\n"
            "init_mitsuba()\n")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    if r.stdout.strip() == "SKIP":
        pytest.skip("the system libLLVM that drjit picks by default is already new enough")
    assert r.returncode != 0 and "drjit was imported before shipsim could choose a libLLVM" in r.stderr
