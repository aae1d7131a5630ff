"""``lift-drake sweep --scheduler ADDR`` checks that a Dask scheduler
answers there before it starts: an address that is not one, a server
that says nothing (it hung for ever) or one that sends a banner (Dask
read it as a frame length and tried to allocate 2.82 EiB) is one line
saying what answered."""

import socket
import threading
import time

import pytest

from fault_helpers import one_line, run_cli
from lift_drake.errors import UserError
from lift_drake.sweep import check_scheduler_address

pytestmark = pytest.mark.timing      # rerun beside a load in .ci/run


class Server:
    """A TCP server on localhost that greets each connection with
    ``banner`` (None: says nothing and waits, as an HTTP server does)."""

    def __init__(self, banner: bytes | None):
        self.socket = socket.socket()
        self.socket.bind(("127.0.0.1", 0))
        self.socket.listen()
        self.port = self.socket.getsockname()[1]
        self.banner = banner
        self.connections = []
        threading.Thread(target=self._serve, daemon=True).start()

    def _serve(self):
        while True:
            try:
                connection, _ = self.socket.accept()
            except OSError:
                return
            self.connections.append(connection)
            if self.banner is not None:
                connection.sendall(self.banner)

    def close(self):
        self.socket.close()
        for connection in self.connections:
            connection.close()


@pytest.fixture
def server(request):
    server = Server(request.param)
    yield server
    server.close()


@pytest.mark.parametrize("address, match", [
    ("not-a-url", "must be tcp://HOST:PORT"),
    ("tcp://host", "must be tcp://HOST:PORT"),
    ("http://127.0.0.1:80", "must be tcp://HOST:PORT"),
    ("tcp://127.0.0.1:99999", "port 99999 is invalid"),
])
def test_malformed_addresses(address, match):
    with pytest.raises(UserError, match=match):
        check_scheduler_address(address)


@pytest.mark.parametrize("server", [None], indirect=True)
def test_a_silent_server_is_not_waited_for(server, tmp_path):
    """A plain HTTP server waits for a request: the sweep hung with no
    output. Now: one line after the greeting's timeout."""
    start = time.perf_counter()
    done = run_cli("sweep", "payload_offset", "--scheduler",
                   f"tcp://127.0.0.1:{server.port}", "--out", tmp_path / "o",
                   timeout=120)
    assert done.returncode == 2
    assert "sent nothing in 3 s" in one_line(done)
    assert time.perf_counter() - start < 60
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize("server", [b"SSH-2.0-OpenSSH_9.2p1 Debian\r\n"],
                         indirect=True)
def test_a_server_with_a_banner_is_named(server, tmp_path):
    done = run_cli("sweep", "payload_offset", "--scheduler",
                   f"tcp://127.0.0.1:{server.port}", "--out", tmp_path / "o",
                   timeout=120)
    assert done.returncode == 2
    line = one_line(done)
    assert "is not a Dask scheduler: it sent 'SSH-2.0-OpenSSH_9.2p1" in line
    assert "MemoryError" not in done.stderr


def test_a_closed_port_is_one_line(tmp_path):
    probe = socket.socket()
    probe.bind(("127.0.0.1", 0))
    port = probe.getsockname()[1]
    probe.close()                    # nothing listens there now
    done = run_cli("sweep", "payload_offset", "--scheduler",
                   f"tcp://127.0.0.1:{port}", "--out", tmp_path / "o")
    assert done.returncode == 2
    assert "cannot connect (Connection refused" in one_line(done)


def test_a_real_scheduler_passes_the_check():
    from dask.distributed import LocalCluster

    with LocalCluster(n_workers=0, processes=False, protocol="tcp",
                      dashboard_address=None) as cluster:
        check_scheduler_address(cluster.scheduler_address)
