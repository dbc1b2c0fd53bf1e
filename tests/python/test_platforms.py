"""The three platforms of the packaged FMUs (issue 13, items 1 and 2), proved from this Linux machine:

* linux64: every versioned glibc symbol the .so imports is at most GLIBC_2.17 (so it loads on
  glibc >= 2.17: RHEL 7+, Ubuntu 14.04+, Debian 8+); all the other tests run this same binary;
* win64: the C importer (tests/c_importer/importer.c), cross-compiled with mingw-w64, runs the full
  life cycle of both FMUs under wine and gives the same numbers as the same importer on linux64;
* darwin64: a universal Mach-O dylib with x86_64 and arm64 slices, each exporting the 44 fmi2*
  functions and linked against libSystem only (it cannot be run here: there is no macOS).
"""

from __future__ import annotations

import os
import re
import shutil
import struct
import subprocess
import zipfile

import pytest
from fmpy import read_model_description

from fmu_tools import (CFLAGS, GENERIC_FMUS, IMPORTER_SRC, TESTS, fmu_path, importer, parse_outputs,
                       require_tool, run_importer, scenario_args, summary_counts, unpacked)

FMI2_FUNCTIONS = sorted(re.findall(r'"(fmi2\w+)"', IMPORTER_SRC.read_text().split("N_FMI2_FUNCTIONS")[0]))
SHIM_SRC = TESTS / "c_importer" / "bcryptprimitives_shim.c"
MAX_FMU_BYTES = 5 * 1024 * 1024
# scenarios of the cross-platform comparison: the plant's VGT step (published case 2, 30 -> 25 % at
# t = 1 s) and the controller at its start values with a step of the measured W_c
SCENARIOS = {
    "DieselAirPath": (dict(n_e=1500.0, u_delta=110.0, u_egr=80.0, u_vgt=30.0), {100: dict(u_vgt=25.0)}),
    "AirPathFTC": ({}, {50: dict(W_c=0.2)}),
}


def test_fmu_names_are_the_generic_list():
    assert set(GENERIC_FMUS) == {"DieselAirPath", "AirPathFTC"}


@pytest.mark.parametrize("name", GENERIC_FMUS)
def test_fmu_holds_three_platforms_and_stays_small(name):
    path = fmu_path(name)
    with zipfile.ZipFile(path) as z:
        names = set(z.namelist())
    for b in (f"binaries/linux64/{name}.so", f"binaries/win64/{name}.dll", f"binaries/darwin64/{name}.dylib"):
        assert b in names, f"{b} is missing from {path.name}: build all platforms with `cargo xtask fmu`"
    assert path.stat().st_size < MAX_FMU_BYTES, f"{path.name} is {path.stat().st_size} bytes"


# ---- linux64 --------------------------------------------------------------------------------------
def glibc_versions(lib) -> set[tuple[int, ...]]:
    """The GLIBC_x.y versions of the dynamic symbols of an ELF file (objdump -T)."""
    out = subprocess.run([require_tool("objdump"), "-T", str(lib)], capture_output=True, text=True, check=True).stdout
    return {tuple(int(x) for x in v.split(".")) for v in re.findall(r"\bGLIBC_(\d+(?:\.\d+)+)\b", out)}


@pytest.mark.parametrize("name", GENERIC_FMUS)
def test_linux64_needs_glibc_2_17_at_most(name):
    lib = unpacked(fmu_path(name)) / "binaries" / "linux64" / f"{name}.so"
    versions = glibc_versions(lib)
    assert versions, "no versioned glibc symbol found: objdump output not understood"
    newest = max(versions)
    assert newest <= (2, 17), f"{lib.name} needs GLIBC_{'.'.join(map(str, newest))}"
    out = subprocess.run(["objdump", "-T", str(lib)], capture_output=True, text=True, check=True).stdout
    exported = set(re.findall(r"\.text\s+\S+\s+(?:Base\s+)?(fmi2\w+)$", out, re.M))
    assert sorted(exported) == FMI2_FUNCTIONS


def test_glibc_check_detects_a_newer_glibc():
    """Negative control: the importer compiled here (Debian 12, glibc 2.36) needs a newer glibc."""
    assert max(glibc_versions(importer())) > (2, 17)


# ---- win64 ----------------------------------------------------------------------------------------
def wine() -> str:
    exe = shutil.which("wine64") or ("/usr/lib/wine/wine64" if os.path.exists("/usr/lib/wine/wine64") else None)
    if exe is None:
        pytest.fail("wine64 is not installed (bash scripts/install_cross.sh); these tests need it")
    return exe


@pytest.fixture(scope="module")
def win_tools(tmp_path_factory):
    """importer.exe and the test-only bcryptprimitives.dll, cross-compiled with mingw-w64."""
    gcc = require_tool("x86_64-w64-mingw32-gcc")
    d = tmp_path_factory.mktemp("win64")
    flags = [f for f in CFLAGS if f != "-pthread"]
    r = subprocess.run([gcc, *flags, "-D__USE_MINGW_ANSI_STDIO=1", "-static", "-o", str(d / "importer.exe"),
                        str(IMPORTER_SRC), "-lpthread", "-lm"], capture_output=True, text=True)
    assert r.returncode == 0 and r.stderr == "", f"mingw-w64 build of the importer:\n{r.stderr}"
    r = subprocess.run([gcc, "-std=c99", "-Wall", "-Wextra", "-Werror", "-O1", "-shared", "-o",
                        str(d / "bcryptprimitives.dll"), str(SHIM_SRC), "-ladvapi32"], capture_output=True, text=True)
    assert r.returncode == 0 and r.stderr == "", f"mingw-w64 build of the shim:\n{r.stderr}"
    env = dict(os.environ, WINEPREFIX=str(tmp_path_factory.mktemp("wineprefix")), WINEDEBUG="-all",
               WINEDLLOVERRIDES="mscoree,mshtml=")
    return d, env


def win_fmu(name, tmp_path, tools, shim=True):
    """A copy of the unpacked FMU with (by default) the shim DLL beside binaries/win64/<name>.dll."""
    d, _ = tools
    dst = tmp_path / name
    shutil.copytree(unpacked(fmu_path(name)), dst)
    if shim:
        shutil.copy(d / "bcryptprimitives.dll", dst / "binaries" / "win64")
    return dst


def run_wine(tools, fmu_dir, *args, timeout=600):
    d, env = tools
    return subprocess.run([wine(), str(d / "importer.exe"), *map(str, args), str(fmu_dir)],
                          capture_output=True, text=True, timeout=timeout, env=env)


@pytest.mark.parametrize("name", GENERIC_FMUS)
def test_win64_full_life_cycle_under_wine_matches_linux64(name, tmp_path, win_tools):
    start, at = SCENARIOS[name]
    args = ["--check", "--steps", 200, *scenario_args(start, at)]
    r = run_wine(win_tools, win_fmu(name, tmp_path, win_tools), *args)
    assert r.returncode == 0, f"importer.exe under wine failed:\n{r.stdout[-3000:]}\n{r.stderr[-3000:]}"
    assert "symbols: 44 of 44 FMI 2.0 functions resolve" in r.stdout
    checks, failed = summary_counts(r.stdout)
    assert failed == 0 and checks > 100
    assert len(re.findall(r"^misuse ok: ", r.stdout, re.M)) >= 10
    win = parse_outputs(r.stdout)
    lin_run = run_importer(unpacked(fmu_path(name)), *args, timeout=300)
    assert lin_run.returncode == 0, lin_run.stderr
    lin = parse_outputs(lin_run.stdout)
    real_outputs = [v.name for v in read_model_description(str(fmu_path(name))).modelVariables
                    if v.causality == "output" and v.type == "Real"]
    assert sorted(win) == sorted(lin) == sorted(real_outputs), (sorted(win), real_outputs)
    # both binaries come from the same Rust source with the same optimisations; IEEE arithmetic
    # without fused multiply-add on x86-64 gives the same numbers on both (libm calls may differ
    # in the last bit, hence 1e-12 rather than equality)
    diffs = {k: (win[k], lin[k]) for k in lin if win[k] != pytest.approx(lin[k], rel=1e-12, abs=1e-300)}
    assert not diffs, diffs


def test_win64_threads_under_wine(tmp_path, win_tools):
    start, at = SCENARIOS["DieselAirPath"]
    r = run_wine(win_tools, win_fmu("DieselAirPath", tmp_path, win_tools), "--threads", 8, "--steps", 100,
                 *scenario_args(start, at))
    assert r.returncode == 0, f"{r.stdout[-2000:]}\n{r.stderr[-2000:]}"
    assert "8 instances in 8 threads" in r.stdout and "0 instances differ or failed, 0 values differ" in r.stdout


def test_win64_dll_without_the_shim_does_not_load_under_wine(tmp_path, win_tools):
    """Why the shim exists: wine 8 has no bcryptprimitives.dll (Windows 10+ has), so the DLL does
    not load without it. When this test fails, wine has the DLL and the shim can go."""
    r = run_wine(win_tools, win_fmu("AirPathFTC", tmp_path, win_tools, shim=False), "--check", "--steps", 5)
    assert r.returncode == 1 and "cannot load the FMU binary" in r.stderr, r.stdout + r.stderr


@pytest.mark.parametrize("name", GENERIC_FMUS)
def test_win64_dll_imports_only_system_dlls(name):
    """No mingw runtime DLL (libgcc_s, libwinpthread) is needed beside the FMU's DLL."""
    objdump = require_tool("x86_64-w64-mingw32-objdump")
    dll = unpacked(fmu_path(name)) / "binaries" / "win64" / f"{name}.dll"
    out = subprocess.run([objdump, "-p", str(dll)], capture_output=True, text=True, check=True).stdout
    dlls = {d.lower() for d in re.findall(r"DLL Name: (\S+)", out)}
    system = {"kernel32.dll", "ntdll.dll", "msvcrt.dll", "userenv.dll", "ws2_32.dll", "bcryptprimitives.dll",
              "advapi32.dll", "api-ms-win-core-synch-l1-2-0.dll"}
    assert dlls and dlls <= system, dlls - system
    exported = set(re.findall(r"^\s*\[\s*\d+\] (fmi2\w+)$", out, re.M))
    assert sorted(exported) == FMI2_FUNCTIONS
    m = re.search(r"Time/Date\s+(.+)", out)
    assert m and "1970" in m.group(1), f"link timestamp in the PE header (not reproducible): {m and m.group(1)}"


# ---- darwin64 -------------------------------------------------------------------------------------
CPU = {0x01000007: "x86_64", 0x0100000C: "arm64"}
LC_SYMTAB, LC_LOAD_DYLIB, LC_ID_DYLIB, LC_CODE_SIGNATURE, LC_BUILD_VERSION = 0x2, 0xC, 0xD, 0x1D, 0x32
N_EXT, N_TYPE, N_SECT = 0x01, 0x0E, 0x0E


def macho_slices(data: bytes) -> dict[str, bytes]:
    """The architecture slices of a (universal or thin) Mach-O file."""
    magic = struct.unpack_from(">I", data)[0]
    if magic == 0xCAFEBABE:  # fat header, big endian
        n = struct.unpack_from(">I", data, 4)[0]
        assert 0 < n < 16
        out = {}
        for i in range(n):
            cpu, _sub, off, size, _align = struct.unpack_from(">iiIII", data, 8 + 20 * i)
            out[CPU.get(cpu & 0xFFFFFFFF, hex(cpu))] = data[off:off + size]
        return out
    assert struct.unpack_from("<I", data)[0] == 0xFEEDFACF, "not a 64-bit Mach-O file"
    return {CPU.get(struct.unpack_from("<I", data, 4)[0], "?"): data}


def macho_info(s: bytes) -> dict:
    magic, cpu, _sub, filetype, ncmds, _size, _flags = struct.unpack_from("<IIIIIII", s)
    assert magic == 0xFEEDFACF
    off, info = 32, {"filetype": filetype, "cpu": CPU.get(cpu), "dylibs": [], "exports": set(), "signed": False}
    for _ in range(ncmds):
        cmd, size = struct.unpack_from("<II", s, off)
        if cmd in (LC_LOAD_DYLIB, LC_ID_DYLIB):
            name_off = struct.unpack_from("<I", s, off + 8)[0]
            name = s[off + name_off:off + size].split(b"\0")[0].decode()
            info["dylibs" if cmd == LC_LOAD_DYLIB else "id"] = (info["dylibs"] + [name]) if cmd == LC_LOAD_DYLIB else name
        elif cmd == LC_SYMTAB:
            symoff, nsyms, stroff, _strsize = struct.unpack_from("<IIII", s, off + 8)
            for i in range(nsyms):
                strx, ntype, _nsect, _desc, _value = struct.unpack_from("<IBBHQ", s, symoff + 16 * i)
                if ntype & N_EXT and ntype & N_TYPE == N_SECT:
                    info["exports"].add(s[stroff + strx:s.index(b"\0", stroff + strx)].decode())
        elif cmd == LC_CODE_SIGNATURE:
            info["signed"] = True
        elif cmd == LC_BUILD_VERSION:
            _platform, minos = struct.unpack_from("<II", s, off + 8)
            info["minos"] = f"{minos >> 16}.{(minos >> 8) & 0xFF}"
        off += size
    return info


@pytest.mark.parametrize("name", GENERIC_FMUS)
def test_darwin64_is_universal_and_exports_the_44_functions(name):
    with zipfile.ZipFile(fmu_path(name)) as z:
        data = z.read(f"binaries/darwin64/{name}.dylib")
    slices = macho_slices(data)
    assert set(slices) == {"x86_64", "arm64"}, set(slices)
    for arch, s in slices.items():
        info = macho_info(s)
        assert info["filetype"] == 6, f"{arch}: not a dylib (MH_DYLIB)"
        assert info["cpu"] == arch
        fmi = sorted(e[1:] for e in info["exports"] if e.startswith("_fmi2"))
        assert fmi == FMI2_FUNCTIONS, f"{arch}: {set(FMI2_FUNCTIONS) ^ set(fmi)}"
        assert all(d.startswith("/usr/lib/libSystem") or d.startswith("/usr/lib/libiconv")
                   for d in info["dylibs"]), info["dylibs"]
        assert any("libSystem" in d for d in info["dylibs"])
        # the install name must not be the build folder (reproducible, and nothing of this machine)
        assert info.get("id") == f"@rpath/{name}.dylib", info.get("id")
        assert not re.search(rb"/(work|tmp|root|home)/", s), "a path of the build machine in the binary"
        # Apple silicon refuses unsigned code: the linker's ad-hoc signature must be there
        if arch == "arm64":
            assert info["signed"], "arm64 slice without a code signature (macOS would not load it)"


def test_macho_reader_rejects_an_elf_file():
    """Negative control of the Mach-O reader: the linux64 binary is not Mach-O."""
    lib = unpacked(fmu_path("DieselAirPath")) / "binaries" / "linux64" / "DieselAirPath.so"
    with pytest.raises(AssertionError, match="not a 64-bit Mach-O"):
        macho_slices(lib.read_bytes())
