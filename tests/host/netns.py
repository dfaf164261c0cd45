"""A private network namespace for tests that start servers listening on all interfaces (indiserver).

``PrivateNet()`` starts a holder process in a new network namespace with only
loopback up; ``run(argv)`` runs a command inside it (nsenter), ``popen`` starts
one, and ``socket(...)`` creates a socket inside it from this process (setns in
a short-lived thread: a network namespace belongs to the thread, and a socket
stays in the namespace it was created in).  Needs root (CI runs as root);
``available()`` says whether this machine allows it.
"""

import ctypes
import os
import shutil
import socket as _socket
import subprocess
import threading

CLONE_NEWNET = 0x40000000


def available():
    if os.geteuid() != 0 or not all(shutil.which(t) for t in ("unshare", "nsenter", "ip")):
        return False
    r = subprocess.run(["unshare", "-n", "--", "ip", "link", "set", "lo", "up"], capture_output=True)
    return r.returncode == 0


class PrivateNet:
    def __init__(self):
        self.holder = subprocess.Popen(
            ["unshare", "-n", "--", "sh", "-c", "ip link set lo up && exec sleep 100000"])
        self.ns_path = f"/proc/{self.holder.pid}/ns/net"
        # Wait until the namespace is really the holder's own (after unshare) and lo is up.
        for _ in range(200):
            r = self.run(["ip", "-o", "link", "show", "lo"], check=False)
            if r.returncode == 0 and b"UP" in r.stdout and self._own_ns():
                return
            threading.Event().wait(0.01)
        raise RuntimeError("private network namespace did not come up")

    def _own_ns(self):
        try:
            return os.readlink(self.ns_path) != os.readlink("/proc/self/ns/net")
        except OSError:
            return False

    def nsenter(self, argv):
        return ["nsenter", "-t", str(self.holder.pid), "-n", "--"] + list(argv)

    def run(self, argv, check=True, timeout=30, **kw):
        return subprocess.run(self.nsenter(argv), capture_output=True, check=check, timeout=timeout, **kw)

    def popen(self, argv, **kw):
        return subprocess.Popen(self.nsenter(argv), **kw)

    def socket(self, family=_socket.AF_INET, kind=_socket.SOCK_STREAM):
        """A socket created inside the namespace (usable from any thread afterwards)."""
        out = {}

        def make():
            libc = ctypes.CDLL(None, use_errno=True)
            fd = os.open(self.ns_path, os.O_RDONLY)
            try:
                if libc.setns(fd, CLONE_NEWNET) != 0:
                    out["err"] = OSError(ctypes.get_errno(), "setns failed")
                    return
            finally:
                os.close(fd)
            try:
                out["sock"] = _socket.socket(family, kind)
            except OSError as e:
                out["err"] = e

        t = threading.Thread(target=make)     # this thread ends inside the namespace; no one reuses it
        t.start()
        t.join()
        if "err" in out:
            raise out["err"]
        return out["sock"]

    def close(self):
        self.holder.kill()
        self.holder.wait()
