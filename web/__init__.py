"""The local web app of ``ipu serve`` (docs/ui.md): a preferences page and a plan-and-run
page for the person beside the robot, served by Starlette on uvicorn."""
