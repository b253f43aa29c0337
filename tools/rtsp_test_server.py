#!/usr/bin/python3
"""A local RTSP camera stand-in for tests and demos: GStreamer's RTSP server library
(Debian gir1.2-gst-rtsp-server-1.0, gstreamer1.0-plugins-good) serving a live test pattern, or a
video file decoded and re-encoded, as MJPEG over RTP at rtsp://127.0.0.1:PORT/cam.

  tools/rtsp_test_server.py --port 8554                 # moving test pattern, 10 fps, 320x240
  tools/rtsp_test_server.py --port 8554 --file vtest.avi
  tools/rtsp_test_server.py --port 8554 --frozen        # the same image forever (frozen camera)
  tools/rtsp_test_server.py --port 8554 --file cam.mp4 --passthrough
                     # the file's own H.264 as RTP/H.264, no decoding or re-encoding here (paced
                     # at its timestamps, as a camera sends it: tools/bench_live.sh ... rtsp)

Binds to 127.0.0.1 only. Prints "READY" on stdout once listening. Stop it with SIGTERM / SIGKILL.
"""
import argparse
import signal
import sys

import gi

gi.require_version("Gst", "1.0")
gi.require_version("GstRtspServer", "1.0")
from gi.repository import GLib, Gst, GstRtspServer  # noqa: E402


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--port", type=int, required=True)
    ap.add_argument("--file", help="video file to serve (looped by the client's reconnects)")
    ap.add_argument("--fps", type=int, default=10)
    ap.add_argument("--width", type=int, default=320)
    ap.add_argument("--height", type=int, default=240)
    ap.add_argument("--frozen", action="store_true", help="serve one still image forever")
    ap.add_argument("--passthrough", action="store_true",
                    help="with --file (MP4, H.264): send its H.264 as it is (RTP/H.264)")
    a = ap.parse_args()
    if a.passthrough and not a.file:
        ap.error("--passthrough needs --file")

    Gst.init(None)
    caps = f"video/x-raw,width={a.width},height={a.height},framerate={a.fps}/1"
    if a.file:
        src = (f"filesrc location={a.file} ! decodebin ! videoconvert ! videoscale ! "
               f"videorate ! {caps}")
    elif a.frozen:
        # One pattern frame, repeated: bit-identical frames with advancing timestamps.
        src = f"videotestsrc is-live=true pattern=solid-color foreground-color=0xff336699 ! {caps}"
    else:
        src = f"videotestsrc is-live=true pattern=ball ! {caps}"
    # RTP/JPEG carries 4:2:0 only.
    launch = (f"( {src} ! videoconvert ! video/x-raw,format=I420 ! jpegenc quality=80 ! "
              f"rtpjpegpay name=pay0 pt=26 )")
    if a.passthrough:
        # SPS/PPS before every key frame, so that a client can start mid-stream.
        launch = (f"( filesrc location={a.file} ! qtdemux ! h264parse config-interval=-1 ! "
                  f"rtph264pay name=pay0 pt=96 config-interval=-1 )")

    server = GstRtspServer.RTSPServer()
    server.set_address("127.0.0.1")
    server.set_service(str(a.port))
    factory = GstRtspServer.RTSPMediaFactory()
    factory.set_launch(launch)
    factory.set_shared(True)
    server.get_mount_points().add_factory("/cam", factory)
    if server.attach(None) == 0:
        print(f"cannot listen on 127.0.0.1:{a.port}", file=sys.stderr)
        return 1
    loop = GLib.MainLoop()
    signal.signal(signal.SIGTERM, lambda *_: loop.quit())
    print("READY", flush=True)
    loop.run()
    return 0


if __name__ == "__main__":
    sys.exit(main())
