"""Tests of the clients in other languages (clients/) and the router (deploy/), run as programs."""
