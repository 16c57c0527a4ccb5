"""The `meco` commands, a module per group, each importing at its top what it runs; the parser names them, so a
command loads only its own: `meco serve` no physics, `meco sim` no web server."""
