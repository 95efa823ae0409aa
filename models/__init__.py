"""The built-in robot models, installed as package data (``linearity._models``); see README.md here."""
