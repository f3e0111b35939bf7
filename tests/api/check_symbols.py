"""What a shared library exports (api.symbols): every dynamic symbol it
defines, demangled, must belong to sbv or to the C++ standard library's
templates instantiated for it; none may be a dependency's (Embree, TBB,
TinyGLTF, OpenImageIO, OpenEXR, Imath, nlohmann-json). The API must be
there: at least 100 sbv:: symbols, among them sbv::load_gltf.

Usage: check_symbols.py LIBRARY
       check_symbols.py --library-of NAME LIBRARY   (the control: checks the
       library NAME that LIBRARY links, found with ldd, which must fail)
"""
import re
import subprocess
import sys

DEPENDENCY = re.compile(r"^(rtc[A-Z]|embree::|tbb::|oneapi::|tinygltf::|OpenImageIO|OIIO|Imf|Imath|nlohmann::)")
PREFIXES = ("typeinfo name for ", "typeinfo for ", "vtable for ", "VTT for ", "guard variable for ", "construction vtable for ")


def entity(demangled):
    """The symbol's entity: its qualified name without return type,
    parameters or the 'typeinfo for' kind of prefix."""
    s = demangled
    for p in PREFIXES:
        if s.startswith(p):
            s = s[len(p):]
    # Drop a leading return type ("void std::vector<...>::f(...)"): the
    # entity starts at the first top-level token that contains "::".
    depth, start = 0, 0
    for i, c in enumerate(s):
        if c in "<(":
            if c == "(" and depth == 0:
                return s[start:i]
            depth += 1
        elif c in ">)":
            depth -= 1
        elif c == " " and depth == 0:
            start = i + 1
    return s[start:]


def exports(lib):
    out = subprocess.run(["nm", "-DC", "--defined-only", lib], check=True, capture_output=True, text=True).stdout
    syms = []
    for line in out.splitlines():
        parts = line.split(" ", 2)
        if len(parts) == 3 and parts[1] not in ("U", "w", "v"):
            syms.append(parts[2])
    return syms


def main(argv):
    lib = argv[-1]
    control = len(argv) == 4 and argv[1] == "--library-of"
    if control:
        ldd = subprocess.run(["ldd", lib], check=True, capture_output=True, text=True).stdout
        found = [l.split("=>")[1].split()[0] for l in ldd.splitlines() if "=>" in l and argv[2] in l.split("=>")[0]]
        if not found:
            print(f"{lib} does not link {argv[2]}")
            return 1
        lib = found[0]
    syms = exports(lib)
    bad = [s for s in syms if DEPENDENCY.match(entity(s))]
    ours = [s for s in syms if entity(s).startswith("sbv::")]
    print(f"{lib}: {len(syms)} exported symbols, {len(ours)} of sbv")
    if bad:
        print(f"{lib} exports {len(bad)} symbol(s) of a dependency:")
        for s in bad[:20]:
            print("  " + s[:200])
        return 1
    if control:
        print("the control found no dependency symbol: the check cannot fail")
        return 1
    if len(ours) < 100 or not any(entity(s) == "sbv::load_gltf" for s in ours):
        print("the API is not exported (fewer than 100 sbv:: symbols, or no sbv::load_gltf)")
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
