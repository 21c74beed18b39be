"""Panel builders: ``build(client, state, ...) -> Handles`` adds widgets whose callbacks
only change the state; ``update(handles, state, ...)`` pushes a redraw into them."""
