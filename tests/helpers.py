"""Small readers used by tests to compare datasets (independent of datagen's own reader)."""

from __future__ import annotations

from pathlib import Path

import pyarrow as pa
import pyarrow.parquet as pq


def read_all(root: Path, table: str) -> pa.Table:
    """Concatenate one table over every shard, sorted by its natural key."""
    parts = [pq.read_table(d / f"{table}.parquet") for d in sorted((Path(root) / "shards").iterdir())
             if not d.name.startswith(".")]
    tbl = pa.concat_tables(parts)
    keys = {"samples": [("sample_id", "ascending")], "frames": [("episode_id", "ascending"), ("step", "ascending")],
            "episodes": [("episode_id", "ascending")], "instructions": [("instruction_id", "ascending")]}[table]
    return tbl.sort_by(keys)


def same_data(a: Path, b: Path) -> bool:
    return all(read_all(a, t).equals(read_all(b, t)) for t in ("samples", "frames", "episodes", "instructions"))


class LoopbackServer:
    """A real HTTP server on 127.0.0.1 in a thread, for fakes of outside services (a policy
    server, an LLM endpoint). `answer(path, body) -> (status, bytes, headers)` decides."""

    def __init__(self, answer):
        import json
        import threading
        from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer

        class Handler(BaseHTTPRequestHandler):
            def log_message(self, *a):
                pass

            def do_POST(self):  # noqa: N802
                body = json.loads(self.rfile.read(int(self.headers["Content-Length"])))
                status, data, headers = answer(self.path, body)
                self.send_response(status)
                for k, v in headers.items():
                    self.send_header(k, v)
                self.send_header("Content-Type", "application/json")
                self.send_header("Content-Length", str(len(data)))
                self.end_headers()
                self.wfile.write(data)

        self.httpd = ThreadingHTTPServer(("127.0.0.1", 0), Handler)
        self.base = f"http://127.0.0.1:{self.httpd.server_address[1]}"
        threading.Thread(target=self.httpd.serve_forever, daemon=True).start()

    def close(self) -> None:
        self.httpd.shutdown()
        self.httpd.server_close()
