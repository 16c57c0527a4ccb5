"""The LLM planning layer: an OpenAI-protocol client, prompts and reply parsing in RoCoBench's format, the
Central and RoCo dialog planners, and the feedback loop that plans and executes a task in the twin."""
