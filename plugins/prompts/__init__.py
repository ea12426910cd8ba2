"""Prompt templates of the llm anticipator (package data)."""
