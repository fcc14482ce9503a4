"""The FMUs of ``--platforms all``: linux64 (glibc 2.17), win64, darwin64 (x86_64 + signed
arm64), each exporting exactly the fmi2 co-simulation functions.

The symbol tables are read with lief (ELF, PE, Mach-O). The expected function list comes
from fmpy's copy of the standard header fmi2Functions.h, not from this project's code.
"""
import hashlib
import re
import struct
import zipfile

import lief
import pytest
from aspifmu import fmubuild
from fmpy.validation import validate_fmu

# Symbols a linker defines in every shared library it writes, whatever the sources say.
ELF_LINKER_DEFINED = {"_init", "_fini", "_edata", "_end", "__bss_start"}
MACHO_LINKER_DEFINED = {"__mh_dylib_header", "___dso_handle"}  # the image's header, its handle
BINARIES = {"linux64": ".so", "win64": ".dll", "darwin64": ".dylib"}


def fmi2_cosimulation_functions():
    """Every FMI2_Export function of fmi2Functions.h except the Model Exchange section."""
    text = (fmubuild.fmi_include_dir() / "fmi2Functions.h").read_text()
    body = text[text.index("Common Functions", text.index("#define fmi2Version")):]
    me_start = body.index("Functions for FMI2 for Model Exchange")
    me_end = body.index("Functions for FMI2 for Co-Simulation", me_start)
    kept = body[:me_start] + body[me_end:]
    names = set(re.findall(r"FMI2_Export\s+\w+TYPE\s+(fmi2\w+)\s*;", kept))
    assert len(names) == 34 and "fmi2DoStep" in names and "fmi2SetTime" not in names
    return names


@pytest.fixture(scope="session")
def binaries(all_fmus, tmp_path_factory):
    """(model id, platform) -> path of the extracted binary."""
    out = tmp_path_factory.mktemp("binaries")
    result = {}
    for model_id, fmu in all_fmus.items():
        with zipfile.ZipFile(fmu) as zf:
            for platform, suffix in BINARIES.items():
                path = out / platform / f"{model_id}{suffix}"
                path.parent.mkdir(exist_ok=True)
                path.write_bytes(zf.read(f"binaries/{platform}/{model_id}{suffix}"))
                result[model_id, platform] = path
    return result


def test_all_platforms_in_every_fmu_and_fmpy_validates(all_fmus):
    assert set(all_fmus) == set(fmubuild.model_ids())
    for fmu in all_fmus.values():
        with zipfile.ZipFile(fmu) as zf:
            folders = {n.split("/")[1] for n in zf.namelist() if n.startswith("binaries/")}
        assert folders == set(BINARIES)
        assert validate_fmu(str(fmu)) == []


def _elf_exports(path):
    b = lief.ELF.parse(str(path))
    return {s.name for s in b.dynamic_symbols
            if s.shndx != 0 and s.binding in (lief.ELF.Symbol.BINDING.GLOBAL, lief.ELF.Symbol.BINDING.WEAK)
            and s.visibility == lief.ELF.Symbol.VISIBILITY.DEFAULT} - ELF_LINKER_DEFINED


def _pe_exports(path):
    b = lief.PE.parse(str(path))
    return {e.name for e in b.get_export().entries}


def _macho_slices(path):
    fat = lief.MachO.parse(str(path))
    return [fat.at(i) for i in range(fat.size)]


def _macho_exports(binary):
    names = {s.name for s in binary.exported_symbols} - MACHO_LINKER_DEFINED
    assert all(n.startswith("_") for n in names)
    return {n[1:] for n in names}  # Mach-O C symbols carry a leading underscore


def test_only_the_fmi2_cosimulation_functions_are_exported(binaries):
    expected = fmi2_cosimulation_functions()
    for (model_id, platform), path in binaries.items():
        if platform == "linux64":
            found = [_elf_exports(path)]
        elif platform == "win64":
            found = [_pe_exports(path)]
        else:
            found = [_macho_exports(s) for s in _macho_slices(path)]
        for exports in found:
            assert exports == expected, (model_id, platform, sorted(exports ^ expected))


def test_native_binary_exports_only_fmi2_functions(fmus, tmp_path):
    platform = fmubuild.native_platform()
    if platform is None or platform.name != "linux64":
        pytest.skip("the native check reads an ELF binary (linux64 host)")
    for model_id, fmu in fmus.items():
        path = tmp_path / f"{model_id}.so"
        with zipfile.ZipFile(fmu) as zf:
            path.write_bytes(zf.read(f"binaries/linux64/{model_id}.so"))
        assert _elf_exports(path) == fmi2_cosimulation_functions(), model_id


def test_linux64_needs_no_glibc_newer_than_2_17(binaries):
    for model_id in fmubuild.model_ids():
        b = lief.ELF.parse(str(binaries[model_id, "linux64"]))
        versions = {aux.name for req in b.symbols_version_requirement for aux in req.get_auxiliary_symbols()}
        glibc = {tuple(int(x) for x in v[len("GLIBC_"):].split(".")) for v in versions if v.startswith("GLIBC_")}
        assert glibc, (model_id, versions)  # it does link glibc (exp, log, ...)
        assert max(glibc) <= (2, 17), (model_id, sorted(versions))
        assert {lib for lib in b.libraries} <= {"libc.so.6", "libm.so.6"}, (model_id, b.libraries)


def test_win64_imports_only_system_dlls(binaries):
    """KERNEL32 and the Universal C Runtime (api-ms-win-crt-*: part of Windows 10 and
    later, an update for 7 and 8.1), which zig's mingw-w64 links by default."""
    for model_id in fmubuild.model_ids():
        b = lief.PE.parse(str(binaries[model_id, "win64"]))
        assert b.header.machine == lief.PE.Header.MACHINE_TYPES.AMD64
        imports = {i.name.lower() for i in b.imports}
        assert "kernel32.dll" in imports
        assert all(n == "kernel32.dll" or n.startswith("api-ms-win-crt-") for n in imports), (model_id, imports)


def _code_directory_checks(slice_bytes, signature):
    """Checks the ad-hoc signature's CodeDirectory: every page hash equals the SHA-256 of
    that page of the slice (lief exposes the signature blob, not its contents)."""
    magic, _length, count = struct.unpack_from(">III", signature, 0)
    assert magic == 0xFADE0CC0  # CSMAGIC_EMBEDDED_SIGNATURE
    for i in range(count):
        _slot, offset = struct.unpack_from(">II", signature, 12 + 8 * i)
        if struct.unpack_from(">I", signature, offset)[0] != 0xFADE0C02:  # CSMAGIC_CODEDIRECTORY
            continue
        (_m, _l, _version, flags, hash_offset, _ident, _n_special, n_code, code_limit, hash_size, hash_type,
         _platform, page_log2) = struct.unpack_from(">IIIIIIIIIBBBB", signature, offset)
        assert flags & 0x2, "not an ad-hoc signature"   # CS_ADHOC
        assert hash_type == 2 and hash_size == 32        # SHA-256
        page = 1 << page_log2
        assert n_code == (code_limit + page - 1) // page
        for k in range(n_code):
            expected = signature[offset + hash_offset + 32 * k: offset + hash_offset + 32 * (k + 1)]
            chunk = slice_bytes[k * page: min((k + 1) * page, code_limit)]
            assert hashlib.sha256(chunk).digest() == expected, f"page {k} does not match its hash"
        return
    raise AssertionError("no CodeDirectory in the signature")


def test_darwin64_is_universal_with_a_signed_arm64_slice(binaries):
    for model_id in fmubuild.model_ids():
        path = binaries[model_id, "darwin64"]
        assert struct.unpack_from(">I", path.read_bytes(), 0)[0] == 0xCAFEBABE  # FAT_MAGIC
        slices = {s.header.cpu_type: s for s in _macho_slices(path)}
        assert set(slices) == {lief.MachO.Header.CPU_TYPE.X86_64, lief.MachO.Header.CPU_TYPE.ARM64}
        arm = slices[lief.MachO.Header.CPU_TYPE.ARM64]
        assert arm.has_code_signature, model_id
        data = path.read_bytes()
        cs = arm.code_signature
        start = arm.fat_offset
        _code_directory_checks(data[start:start + cs.data_offset + cs.data_size],
                               data[start + cs.data_offset:start + cs.data_offset + cs.data_size])
        for s in slices.values():
            assert s.header.file_type == lief.MachO.Header.FILE_TYPE.DYLIB


@pytest.mark.platforms
@pytest.mark.slow
def test_darwin64_slices_carry_a_fixed_install_name(binaries):
    """Issue 20: the install name (LC_ID_DYLIB) was the temporary path each slice was linked at,
    different per build and per slice; it is @rpath/<Id>.dylib in both slices."""
    for model_id in fmubuild.model_ids():
        for s in _macho_slices(binaries[model_id, "darwin64"]):
            ids = [c.name for c in s.commands if c.command == lief.MachO.LoadCommand.TYPE.ID_DYLIB]
            assert ids == [f"@rpath/{model_id}.dylib"], (model_id, s.header.cpu_type, ids)
