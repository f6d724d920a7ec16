"""meshcat's ZMQ/websocket server with one more page: /fwmav/, the viewer with the overlay of
viz.overlay (legend, simulated-time readout). Run as `python -m fwmav_swarm.viz.meshcat_page`
(what viz.server.MeshcatServer starts); prints zmq_url= and web_url= like meshcat's own server, the
web URL being the /fwmav/ page. meshcat's /static/ page is still served (without the overlay)."""
from __future__ import annotations

import sys


def main(argv: list[str] | None = None) -> None:
    import tornado.web
    from meshcat.servers import zmqserver as z

    from .overlay import page_html

    page = page_html("fwmav-swarm (meshcat)")

    class Page(tornado.web.RequestHandler):
        def get(self):
            self.set_header("Content-Type", "text/html; charset=utf-8")
            self.set_header("Cache-Control", "no-store, no-cache, must-revalidate, max-age=0")
            self.write(page)

    class Bridge(z.ZMQWebSocketBridge):
        def make_app(self):
            app = super().make_app()
            app.add_handlers(r".*", [(r"/fwmav/?", Page)])
            return app

    bridge = Bridge()
    bridge.web_url = bridge.web_url.replace("/static/", "/fwmav/")
    print(f"zmq_url={bridge.zmq_url}", flush=True)
    print(f"web_url={bridge.web_url}", flush=True)
    try:
        bridge.run()
    except KeyboardInterrupt:
        pass


if __name__ == "__main__":
    main(sys.argv[1:])
