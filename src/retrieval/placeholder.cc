// Placeholder translation unit so the library exists before its first source file lands.
