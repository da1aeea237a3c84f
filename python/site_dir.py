"""Prints where this interpreter looks for modules under the install prefix argv[1], relative to it:
its default scheme's platlib when that lies under the prefix (Debian's python3 and /usr/local:
lib/python3.X/dist-packages), else the standard layout lib/python3.X/site-packages (under ~/.local
that is the user site). Used by python/CMakeLists.txt's install rule, at install time."""
import os
import sys
import sysconfig

prefix = os.path.normpath(os.path.abspath(sys.argv[1]))
plat = os.path.normpath(sysconfig.get_path("platlib"))
if not plat.startswith(prefix + os.sep):
    plat = sysconfig.get_path("platlib", "posix_prefix", vars={"platbase": prefix, "base": prefix})
print(os.path.relpath(plat, prefix))
