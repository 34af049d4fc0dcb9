#!/usr/bin/env bash
# Builds (or reuses) a Debian 12 "bookworm" arm64 sysroot holding the -dev packages tvp
# builds against, for cmake/toolchains/aarch64-linux-gnu.cmake and for running the
# aarch64 programs and tests under qemu-user (`qemu-aarch64 -L SYSROOT`).
#
#   tools/make-sysroot.sh            prints the sysroot's path on stdout (builds it first
#                                    if the cache has none for this package list)
#   tools/make-sysroot.sh --print-key   prints only the cache key
#
# Why a sysroot and not multiarch: libopencv-dev:arm64 does not co-install with the amd64
# one (and would change the host), so the arm64 packages are unpacked into a directory.
#
# How: `mmdebstrap --variant=extract` downloads the packages below and their hard
# dependencies for arm64 and unpacks them; no maintainer script runs, so nothing needs
# binfmt_misc, qemu-user-static in a chroot, or mounts (`--mode=chrootless`: no root).
# Two things the maintainer scripts would have done are done here instead:
#   - absolute symlinks (e.g. libfoo.so -> /lib/aarch64-linux-gnu/libfoo.so.1) are made
#     relative, so they resolve inside the sysroot and not on the host;
#   - the update-alternatives links libblas.so.3 / liblapack.so.3 (and the unversioned
#     .so) are created; without them libopencv_core.so does not link;
#   - dpkg's status file lists the unpacked packages, so `dpkg --root` can check that our
#     .deb's dependencies are met by the sysroot.
# /dev and /tmp are left out (see below: they would shadow the host's under qemu -L).
#
# Packages come from the machine's own Debian apt sources (the entries of
# /etc/apt/sources.list{,.d/*} that point at a Debian archive), or from the one-line-style
# sources.list named by TVP_SYSROOT_SOURCES.
#
# Cache: ${TVP_SYSROOT_CACHE:-${XDG_CACHE_HOME:-$HOME/.cache}/tvp}/sysroot-bookworm-arm64-KEY,
# KEY = hash of the suite, the package list and the post-processing's format number. A finished
# sysroot carries .tvp-sysroot-complete; a half-built one is never used. Set
# TVP_SYSROOT=DIR to skip all of this and use a sysroot you already have (a board
# vendor's SDK, for instance).
#
# Needs: mmdebstrap, python3 (tools/install-deps.sh --cross installs them).
set -euo pipefail

suite=bookworm
arch=arm64
triplet=aarch64-linux-gnu

# The -dev packages of tools/install-deps.sh (arm64 versions), plus the C/C++ runtime
# development files the cross compiler links against.
packages=(
  libc6-dev libstdc++-12-dev
  libopencv-dev libeigen3-dev libgeographiclib-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  libcli11-dev libtomlplusplus-dev nlohmann-json3-dev
  libsystemd-dev libcamera-dev libapriltag-dev
  # Recordings (src/recording): FFmpeg's libraries and zstd, as in install-deps.sh.
  libavformat-dev libavcodec-dev libavutil-dev libzstd-dev
)

# Bump when the post-processing below changes, so cached sysroots are rebuilt.
format=4
key=$(printf '%s\n' "$suite" "$arch" "$format" "${packages[@]}" | sha256sum | cut -c1-16)
if [ "${1:-}" = "--print-key" ]; then
  echo "$key"
  exit 0
fi

if [ -n "${TVP_SYSROOT:-}" ]; then
  [ -d "$TVP_SYSROOT/usr/lib/$triplet" ] || {
    echo "make-sysroot: TVP_SYSROOT=$TVP_SYSROOT has no usr/lib/$triplet" >&2
    exit 1
  }
  echo "$TVP_SYSROOT"
  exit 0
fi

cache=${TVP_SYSROOT_CACHE:-${XDG_CACHE_HOME:-$HOME/.cache}/tvp}
dir=$cache/sysroot-$suite-$arch-$key
if [ -f "$dir/.tvp-sysroot-complete" ]; then
  echo "$dir"
  exit 0
fi

for tool in mmdebstrap python3; do
  command -v "$tool" >/dev/null || {
    echo "make-sysroot: $tool not found; run tools/install-deps.sh --cross" >&2
    exit 1
  }
done

mkdir -p "$cache"
work=$(mktemp -d "$cache/.sysroot-build.XXXXXX")
trap 'rm -rf "$work"' EXIT

# The machine's Debian sources as one-line sources.list entries (other vendors' repositories, which
# carry no arm64 packages of ours, are left out).
sources=$work/sources.list
if [ -n "${TVP_SYSROOT_SOURCES:-}" ]; then
  cp "$TVP_SYSROOT_SOURCES" "$sources"
else
  python3 - "$sources" <<'EOF'
import glob, re, sys
out = []
def debian_uri(u):
    return re.search(r"://[^ ]*/debian(-security|-ports)?/?$", u) is not None
for f in sorted(glob.glob("/etc/apt/sources.list.d/*.sources")):
    for stanza in re.split(r"\n\s*\n", open(f).read()):
        fields = {}
        for line in stanza.splitlines():
            if line.startswith("#") or ":" not in line: continue
            k, v = line.split(":", 1)
            fields[k.strip().lower()] = v.strip()
        uris = fields.get("uris", "").split()
        if fields.get("types", "deb").split()[0] != "deb" or not uris: continue
        if fields.get("enabled", "yes").lower() == "no": continue
        if not all(debian_uri(u) for u in uris): continue
        opts = " [signed-by=%s]" % fields["signed-by"] if "signed-by" in fields else ""
        for u in uris:
            for suite in fields["suites"].split():
                out.append("deb%s %s %s %s" % (opts, u, suite, fields.get("components", "main")))
for f in ["/etc/apt/sources.list"] + sorted(glob.glob("/etc/apt/sources.list.d/*.list")):
    try: lines = open(f).read().splitlines()
    except FileNotFoundError: continue
    for line in lines:
        words = re.sub(r"\[[^]]*\]", "", line.split("#", 1)[0]).split()
        if len(words) >= 4 and words[0] == "deb" and debian_uri(words[1]):
            out.append(line.split("#", 1)[0].strip())
if not out:
    sys.exit("make-sysroot: no Debian entries in /etc/apt/sources.list*; set TVP_SYSROOT_SOURCES")
open(sys.argv[1], "w").write("\n".join(out) + "\n")
EOF
fi

echo "make-sysroot: building $dir (${#packages[@]} packages and their dependencies)" >&2
start=$(date +%s)
mmdebstrap --variant=extract --mode=chrootless --architectures=$arch \
  --include="$(IFS=,; echo "${packages[*]}")" \
  --dpkgopt='path-exclude=/usr/share/doc/*' --dpkgopt='path-exclude=/usr/share/man/*' \
  --dpkgopt='path-exclude=/usr/share/locale/*' --dpkgopt='path-exclude=/usr/share/info/*' \
  --skip=cleanup/apt/lists --skip=download/empty --skip=cleanup/apt/cache \
  "$suite" "$work/root" "$sources" >&2

# dpkg's database: the extract variant unpacks without registering anything, so the
# status file (and each package's file list) is written here from the packages' control
# data. `dpkg --root=<copy of the sysroot> -i tvp_*.deb` then checks our package's
# dependencies against what the sysroot holds (tools/ci-aarch64.sh). The .deb files are
# dropped afterwards.
python3 - "$work/root" "$dir" <<'EOF'
import glob, os, subprocess, sys, tarfile, io
root, final = sys.argv[1], sys.argv[2]
entries = []
os.makedirs(os.path.join(root, "var/lib/dpkg/info"), exist_ok=True)
# "1": the multiarch database layout (list files named pkg:arch.list for Multi-Arch: same
# packages); without it dpkg reads pkg.list and finds none of those.
with open(os.path.join(root, "var/lib/dpkg/info/format"), "w") as f:
    f.write("1\n")
for sub in ("updates", "triggers"):
    os.makedirs(os.path.join(root, "var/lib/dpkg", sub), exist_ok=True)
for deb in sorted(glob.glob(os.path.join(root, "var/cache/apt/archives/*.deb"))):
    control = subprocess.run(["dpkg-deb", "-f", deb], check=True, capture_output=True, text=True).stdout
    lines = control.rstrip("\n").split("\n")
    entries.append(lines[0] + "\nStatus: install ok installed\n" + "\n".join(lines[1:]) + "\n")
    name = lines[0].split(":", 1)[1].strip()
    tar = subprocess.run(["dpkg-deb", "--fsys-tarfile", deb], check=True, capture_output=True).stdout
    paths = subprocess.run(["tar", "-t"], input=tar, check=True, capture_output=True).stdout.decode()
    listing = sorted({"/" + p.lstrip("./").rstrip("/") for p in paths.splitlines()} - {"/"})
    # dpkg-shlibdeps (CPack, cross case) finds a library as <sysroot>/usr/lib/...; the
    # sysroot-prefixed path of each shared library is listed too, so that dpkg-query
    # --search maps it to its package. (Paths inside the sysroot are unaffected.)
    listing += [final + p for p in listing if ".so" in os.path.basename(p)]
    stem = name + (":arm64" if "\nMulti-Arch: same" in "\n" + control else "")
    info = os.path.join(root, "var/lib/dpkg/info")
    with open(os.path.join(info, stem + ".list"), "w") as f:
        f.write("/.\n" + "\n".join(listing) + "\n")
    # shlibs and symbols: what dpkg-shlibdeps reads for the minimal versions.
    ctrl = subprocess.run(["dpkg-deb", "--ctrl-tarfile", deb], check=True, capture_output=True).stdout
    with tarfile.open(fileobj=io.BytesIO(ctrl)) as t:
        for member in t.getmembers():
            base = os.path.basename(member.name)
            if base in ("shlibs", "symbols") and member.isfile():
                with open(os.path.join(info, stem + "." + base), "wb") as f:
                    f.write(t.extractfile(member).read())
if not entries:
    sys.exit("make-sysroot: mmdebstrap left no .deb files to register")
with open(os.path.join(root, "var/lib/dpkg/status"), "w") as f:
    f.write("\n".join(entries))
for deb in glob.glob(os.path.join(root, "var/cache/apt/archives/*.deb")):
    os.unlink(deb)
print("make-sysroot: %d packages registered in var/lib/dpkg/status" % len(entries), file=sys.stderr)
EOF

python3 - "$work/root" "$triplet" <<'EOF'
import os, shutil, sys
root, triplet = sys.argv[1], sys.argv[2]
# 0. No device nodes or /tmp: qemu-aarch64 -L looks a path up in the sysroot first, so a
#    sysroot /dev/ptmx (whose pts/ sibling is empty) breaks openpty() under emulation, and a
#    sysroot /tmp would hide the host's. Without them the host's are used.
for d in ("dev", "tmp"):
    shutil.rmtree(os.path.join(root, d), ignore_errors=True)
# 1. Absolute symlinks -> relative ones that resolve inside the sysroot.
fixed = 0
for d, dirs, files in os.walk(root):
    for name in dirs + files:
        p = os.path.join(d, name)
        if not os.path.islink(p): continue
        t = os.readlink(p)
        if not t.startswith("/"): continue
        rel = os.path.relpath(root + t, d)
        os.unlink(p)
        os.symlink(rel, p)
        fixed += 1
# 2. The alternatives update-alternatives would have created (highest Debian priority
#    first: OpenBLAS 100, ATLAS 35, the reference BLAS/LAPACK 10).
libdir = os.path.join(root, "usr/lib", triplet)
made = []
for lib, subdirs in (("libblas", ("openblas-pthread", "openblas-openmp", "openblas-serial", "atlas", "blas")),
                     ("liblapack", ("openblas-pthread", "openblas-openmp", "openblas-serial", "atlas", "lapack"))):
    for suffix in (".so.3", ".so"):
        link = os.path.join(libdir, lib + suffix)
        if os.path.lexists(link): continue
        for sub in subdirs:
            target = os.path.join(libdir, sub, lib + suffix)
            if os.path.exists(target):
                os.symlink(os.path.relpath(target, libdir), link)
                made.append("%s%s -> %s" % (lib, suffix, sub))
                break
print("make-sysroot: %d absolute symlinks made relative; alternatives: %s" % (fixed, ", ".join(made) or "none"),
      file=sys.stderr)
if not any(m.startswith("libblas.so.3") for m in made) and not os.path.exists(os.path.join(libdir, "libblas.so.3")):
    sys.exit("make-sysroot: no libblas.so.3 provider found")
EOF

printf 'suite=%s arch=%s key=%s\npackages=%s\n' "$suite" "$arch" "$key" "${packages[*]}" \
  > "$work/root/.tvp-sysroot-complete"
rm -rf "$dir"
mv "$work/root" "$dir"
# Sysroots of older package lists are not used again (about 1.2 GB each).
for old in "$cache"/sysroot-$suite-$arch-*; do
  [ "$old" = "$dir" ] || rm -rf "$old"
done
echo "make-sysroot: done in $(( $(date +%s) - start )) s, $(du -sh "$dir" | cut -f1)" >&2
echo "$dir"
