"""The live operator page of a run: see the fleet as it moves and stop it.

`mitotiani run --live` and `mitotiani sim --live` serve a local page (server.py, its
routes in app.py, its assets in static/) fed by the run loop through a one-slot mailbox
(state.py) and sending the operator's stop and resume requests back (hold.py). The
observer the loop calls (observer.py) is the only piece the loop knows. docs/live.md.

Nothing is imported here, so that building the command line stays cheap.
"""

# Where the page is served unless told otherwise: this machine only.
DEFAULT_HOST = "127.0.0.1"
DEFAULT_PORT = 8765
