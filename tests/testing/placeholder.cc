// Shared test helpers live in this folder (synthetic scenes, matchers).
