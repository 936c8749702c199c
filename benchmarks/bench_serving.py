"""The dashboard's server beside idle clients: an authenticated request's time with 0 and 20 idle connections.

Half of the idle connections say nothing, half start a request and stall in its headers
(what a slow or stuck browser tab does). A server that one such client blocks answers
only at its time-out; the threaded server answers as fast as with none open.

    python benchmarks/bench_serving.py [--idle 20] [--repeat 20]
"""

from __future__ import annotations

import argparse
import http.client
import socket
import statistics
import tempfile
import threading
import time

from chassisopt.dashboard.server import listen


def request_seconds(port: int, token: str) -> float:
    """Wall time of one authenticated GET of the dashboard's layout."""
    conn = http.client.HTTPConnection("127.0.0.1", port, timeout=60)
    start = time.perf_counter()
    conn.request("GET", "/_dash-layout", headers={"Authorization": f"token {token}", "Host": f"127.0.0.1:{port}"})
    status = conn.getresponse().status
    conn.close()
    if status != 200:
        raise RuntimeError(f"the request answered {status}")
    return time.perf_counter() - start


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--idle", type=int, default=20, help="idle connections to hold open")
    parser.add_argument("--repeat", type=int, default=20, help="requests timed in each case")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as folder:
        board, server = listen(folder, host="127.0.0.1", port=0)
        thread = threading.Thread(target=server.serve_forever, daemon=True)
        thread.start()
        port = server.server_port
        try:
            request_seconds(port, board.token)  # the layout is built once
            alone = statistics.median(request_seconds(port, board.token) for _ in range(args.repeat))
            idle = []
            for k in range(args.idle):
                sock = socket.create_connection(("127.0.0.1", port), timeout=5)
                if k % 2:
                    sock.sendall(b"GET / HTTP/1.1\r\nHost: 127.0.0.1\r\n")
                idle.append(sock)
            beside = [request_seconds(port, board.token) for _ in range(args.repeat)]
            for sock in idle:
                sock.close()
        finally:
            server.shutdown()
            thread.join(10)
            server.server_close()
    print(f"authenticated request, median of {args.repeat}: {1e3 * alone:.1f} ms alone, "
          f"{1e3 * statistics.median(beside):.1f} ms beside {args.idle} idle connections "
          f"(max {1e3 * max(beside):.1f} ms; ratio {statistics.median(beside) / alone:.2f})")


if __name__ == "__main__":
    main()
