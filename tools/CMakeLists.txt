# Command-line tools. Each tool lives in tools/<name>/.
