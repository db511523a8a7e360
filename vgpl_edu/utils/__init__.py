"""Small shared machinery: seeding (``seeding``) and safe result files and provenance (``io``)."""
