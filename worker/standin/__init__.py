"""The offline LLM stand-in: an OpenAI-protocol HTTP server that reads only the prompt, answers with the
family's expert step in the format asked for, and makes (and fixes) mistakes at configurable rates."""
