"""Serves a folder on 127.0.0.1 with the content types and headers a WebAssembly page needs.

Usage: python3 scripts/serve.py DIR [--port PORT] [--no-isolation]

The page's threads share memory between Web Workers, which a browser allows only on a
cross-origin-isolated page: every response carries `Cross-Origin-Opener-Policy: same-origin` and
`Cross-Origin-Embedder-Policy: require-corp` (`--no-isolation` leaves them out, to see the page's
one-thread fallback).
"""

import argparse
import functools
import http.server


class Handler(http.server.SimpleHTTPRequestHandler):
    isolated = True
    extensions_map = {
        **http.server.SimpleHTTPRequestHandler.extensions_map,
        ".wasm": "application/wasm",
        ".js": "text/javascript",
        ".json": "application/json",
        ".onnx": "application/octet-stream",
        ".txt": "text/plain; charset=utf-8",
    }

    def end_headers(self):
        # Always revalidate: a rebuilt page must not run against a cached wasm module.
        self.send_header("Cache-Control", "no-cache")
        self.send_header("X-Content-Type-Options", "nosniff")
        if self.isolated:
            self.send_header("Cross-Origin-Opener-Policy", "same-origin")
            self.send_header("Cross-Origin-Embedder-Policy", "require-corp")
        super().end_headers()

    def log_message(self, format, *args):
        pass


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("dir")
    parser.add_argument("--port", type=int, default=8000)
    parser.add_argument("--no-isolation", action="store_true",
                        help="leave out COOP/COEP: the page then runs on one thread")
    args = parser.parse_args()
    Handler.isolated = not args.no_isolation
    handler = functools.partial(Handler, directory=args.dir)
    with http.server.ThreadingHTTPServer(("127.0.0.1", args.port), handler) as server:
        host, port = server.server_address[:2]
        print(f"pnvs web demo: http://{host}:{port}/  (Ctrl-C stops it)", flush=True)
        try:
            server.serve_forever()
        except KeyboardInterrupt:
            pass


if __name__ == "__main__":
    main()
